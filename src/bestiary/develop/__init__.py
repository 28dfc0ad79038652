"""Development: genome -> phenotype (parts tree and wired brain)."""
