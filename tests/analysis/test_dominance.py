"""The dominance tournament's rule on hand-made CIAO margins, and the master tournament's means."""

from bestiary.analysis.arms import Ciao, Level, dominance_levels, master_from

W, L, D = 2, -2, 0  # species A's champion (row) beat / lost to / drew with species B's (column)


def test_levels_alternate_and_each_beats_every_earlier_level_of_the_other_species():
    margin = [
        #  B0 B1 B2 B3 B4
        [W, L, L, L, L],  # A0: beats B0 -> level 1 (generation 0's winner)
        [W, D, W, L, W],  # A1: B1 (level 2) is not beaten
        [W, W, W, L, W],  # A2: beats B1 -> level 3; B2 beats A0 but not A2
        [W, W, W, W, W],  # A3: beats B1 and B3 -> level 5, in B3's generation
        [W, W, W, W, W],  # A4 beats everyone, but B holds no new level since A3: no level
    ]
    # column B3 loses to nobody but A3: it beats A0 and A2 -> level 4; B4 beats A0, A2, not A3
    generations = (0, 2, 4, 6, 8)
    levels = dominance_levels(margin, generations)
    assert levels == (Level(1, 0, 0), Level(2, 1, 2), Level(3, 0, 4), Level(4, 1, 6), Level(5, 0, 6))


def test_species_b_opens_when_it_wins_generation_zero():
    margin = [[L, W], [W, W]]
    assert dominance_levels(margin, (0, 1), species=(2, 3)) == (Level(1, 3, 0), Level(2, 2, 1))


def test_a_draw_in_generation_zero_gives_species_a_the_first_level_and_nothing_else():
    assert dominance_levels([[D, D], [D, D]], (0, 1)) == (Level(1, 0, 0),)


def test_master_tournament_reads_rows_for_a_and_columns_for_b():
    matrix = Ciao((0, 1), (0, 5), fitness=((1.0, 1.5), (0.5, 0.25)),
                  opponent_fitness=((1.0, 0.5), (1.5, 1.75)), margin=((0, 1), (-1, -1)))
    scores = master_from(matrix).scores
    assert scores == ((1.25, 0.375), (1.25, 1.125))
