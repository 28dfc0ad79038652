// Entry of the classic-script bundle src/bestiary/viz/web/three.bundle.min.js (see BUILD.md there):
// three.js and its OrbitControls as one global, THREE, since a page opened from disk (file://)
// cannot load ES modules in Chromium.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
window.THREE = Object.assign({}, THREE, { OrbitControls });
