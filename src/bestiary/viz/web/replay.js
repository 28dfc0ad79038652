// The run report's 3D replay (bestiary.viz.report): a recorded contest drawn with three.js.
//
// Each contest is a classic script replays/<key>.js that sets window.BESTIARY_REPLAYS[key] to
// {fps, times, boxes: [{size, rgba, creature}], frames: [[x, y, z, qw, qx, qy, qz] per box,
// flattened], distances, labels, colours, ground}; it is loaded when picked (a page opened from
// disk may not fetch files, but it may add a script). MuJoCo's world is z-up; the boxes live in
// a group turned so that three.js's y is up. When the first frame is drawn, the page's body gets
// data-replay="drawn" (the tests read it). index.html#KEY shows that contest first.
(function () {
  "use strict";
  var THREE = window.THREE;
  var el = function (id) { return document.getElementById(id); };
  var holder = el("replay"), pick = el("replay-pick"), playButton = el("replay-play");
  var scrub = el("replay-scrub"), timeLabel = el("replay-time"), speedPick = el("replay-speed");
  var legend = el("replay-legend"), status = el("replay-status");
  if (!holder || !pick) { return; }
  if (!THREE) { status.textContent = "three.js did not load"; return; }

  var renderer = new THREE.WebGLRenderer({ antialias: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.shadowMap.enabled = true;
  renderer.shadowMap.type = THREE.PCFShadowMap;
  holder.insertBefore(renderer.domElement, holder.firstChild);
  var scene = new THREE.Scene();
  scene.background = new THREE.Color(0x9fb8cf);
  scene.fog = new THREE.Fog(0x9fb8cf, 18, 45);
  var camera = new THREE.PerspectiveCamera(40, 16 / 9, 0.05, 200);
  camera.position.set(-3.2, 2.4, 3.2);
  var controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.enableDamping = true;
  controls.maxPolarAngle = Math.PI * 0.495;
  scene.add(new THREE.HemisphereLight(0xdfe9f5, 0x4a5a4a, 1.6));
  var sun = new THREE.DirectionalLight(0xffffff, 1.8);
  sun.position.set(3, 8, 2);
  sun.castShadow = true;  // shadows show where the boxes touch the ground
  sun.shadow.mapSize.set(2048, 2048);
  sun.shadow.camera.left = sun.shadow.camera.bottom = -6;
  sun.shadow.camera.right = sun.shadow.camera.top = 6;
  sun.shadow.camera.near = 0.5;
  sun.shadow.camera.far = 30;
  sun.shadow.bias = -0.0005;
  scene.add(sun);
  scene.add(sun.target);

  // the ground: MuJoCo's checker (0.5 m squares) with a line every metre, drawn into one texture
  // tile a metre wide; water (no ground) keeps the lines alone, for scale
  var N = 64, texels = new Uint8Array(4 * N * N);
  for (var y = 0; y < N; y++) {
    for (var x = 0; x < N; x++) {
      var line = x === 0 || y === 0, light = (x < N / 2) !== (y < N / 2);
      var v = line ? [78, 88, 80] : light ? [140, 150, 140] : [118, 128, 118];
      texels.set([v[0], v[1], v[2], 255], 4 * (y * N + x));
    }
  }
  var checker = new THREE.DataTexture(texels, N, N);
  checker.wrapS = checker.wrapT = THREE.RepeatWrapping;
  checker.repeat.set(60, 60);
  checker.magFilter = THREE.LinearFilter;
  checker.minFilter = THREE.LinearMipmapLinearFilter;
  checker.generateMipmaps = true;
  checker.colorSpace = THREE.SRGBColorSpace;
  checker.needsUpdate = true;
  var ground = new THREE.Mesh(new THREE.PlaneGeometry(60, 60), new THREE.MeshLambertMaterial({ map: checker }));
  ground.rotation.x = -Math.PI / 2;
  ground.receiveShadow = true;
  checker.anisotropy = renderer.capabilities.getMaxAnisotropy();
  scene.add(ground);
  var grid = new THREE.GridHelper(60, 60, 0x5b6a7a, 0x5b6a7a);
  grid.visible = false;
  scene.add(grid);
  var world = new THREE.Group();  // MuJoCo's frame: z up
  world.rotation.x = -Math.PI / 2;
  scene.add(world);

  var replay = null, meshes = [], playing = true, t = 0, last = null, speed = 1, shown = -1;
  var loading = {};

  function resize() {
    var w = holder.clientWidth || 960, h = holder.clientHeight || 540;
    renderer.setSize(w, h, false);
    renderer.domElement.style.width = "100%";
    renderer.domElement.style.height = "100%";
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
  }
  window.addEventListener("resize", resize);

  function hex(rgb) {
    return new THREE.Color(rgb[0], rgb[1], rgb[2]);
  }

  function build(data) {
    meshes.forEach(function (m) { world.remove(m); m.geometry.dispose(); });
    meshes = data.boxes.map(function (box) {
      var geometry = new THREE.BoxGeometry(box.size[0], box.size[1], box.size[2]);
      var mesh = new THREE.Mesh(geometry, new THREE.MeshStandardMaterial({
        color: hex(box.rgba), roughness: 0.65, metalness: 0.0 }));
      var edges = new THREE.LineSegments(new THREE.EdgesGeometry(geometry),
        new THREE.LineBasicMaterial({ color: hex(box.rgba).multiplyScalar(0.45) }));
      mesh.add(edges);
      mesh.castShadow = true;
      mesh.receiveShadow = true;
      world.add(mesh);
      return mesh;
    });
    ground.visible = !!data.ground;
    grid.visible = !data.ground;
    legend.innerHTML = "";
    data.labels.forEach(function (label, k) {
      var row = document.createElement("div");
      var swatch = document.createElement("span");
      swatch.className = "swatch";
      swatch.style.background = "#" + hex(data.colours[k]).getHexString();
      row.appendChild(swatch);
      row.appendChild(document.createTextNode(label));
      var d = document.createElement("span");
      d.className = "distance";
      row.appendChild(d);
      legend.appendChild(row);
    });
    // aim at the middle of everything in the first frame
    var box = new THREE.Box3();
    pose(data, 0);
    world.updateMatrixWorld(true);
    meshes.forEach(function (m) { box.expandByObject(m); });
    var centre = box.getCenter(new THREE.Vector3());
    var size = Math.max(2.0, box.getSize(new THREE.Vector3()).length());
    controls.target.copy(centre);
    sun.target.position.set(centre.x, 0, centre.z);
    sun.position.set(centre.x + 3, 10, centre.z + 2);
    camera.position.set(centre.x - 0.6 * size, centre.y + 0.28 * size + 0.5, centre.z + 0.8 * size);
    controls.update();
    scrub.max = String(data.frames.length - 1);
  }

  function pose(data, k) {
    var f = data.frames[k];
    for (var i = 0; i < meshes.length; i++) {
      var o = 7 * i;
      meshes[i].position.set(f[o], f[o + 1], f[o + 2]);
      meshes[i].quaternion.set(f[o + 4], f[o + 5], f[o + 6], f[o + 3]);  // three.js: x, y, z, w
    }
    shown = k;
    scrub.value = String(k);
    timeLabel.textContent = data.times[k].toFixed(2) + " s";
    var rows = legend.querySelectorAll(".distance");
    var d = data.distances.length ? data.distances[k] : null;
    for (var j = 0; j < rows.length; j++) {
      rows[j].textContent = d ? "  " + d[j].toFixed(2) + " m to cube" : "";
    }
  }

  function show(key) {
    var data = (window.BESTIARY_REPLAYS || {})[key];
    if (!data) {
      var option = pick.querySelector('option[value="' + key + '"]');
      if (!option || loading[key]) { return; }
      loading[key] = true;
      status.textContent = "loading " + key + "...";
      var script = document.createElement("script");
      script.src = option.getAttribute("data-src");
      script.onload = function () { show(key); };
      script.onerror = function () { status.textContent = "cannot load " + script.src; };
      document.body.appendChild(script);
      return;
    }
    replay = data;
    pick.value = key;
    build(data);
    t = 0;
    setPlaying(true);
    status.textContent = "";
  }

  function setPlaying(on) {
    playing = on;
    playButton.textContent = on ? "Pause" : "Play";
  }

  playButton.addEventListener("click", function () {
    if (!replay) { return; }
    if (!playing && shown >= replay.frames.length - 1) { t = 0; }
    setPlaying(!playing);
  });
  scrub.addEventListener("input", function () {
    if (!replay) { return; }
    setPlaying(false);
    t = replay.times[Number(scrub.value)];
    pose(replay, Number(scrub.value));
  });
  speedPick.addEventListener("change", function () { speed = Number(speedPick.value) || 1; });
  pick.addEventListener("change", function () { show(pick.value); });
  document.querySelectorAll("button.watch").forEach(function (b) {
    b.addEventListener("click", function () {
      show(b.getAttribute("data-key"));
      holder.scrollIntoView({ behavior: "smooth", block: "center" });
    });
  });
  document.addEventListener("keydown", function (e) {
    if (e.key === " " && e.target === document.body) { e.preventDefault(); playButton.click(); }
  });

  function frame(now) {
    requestAnimationFrame(frame);
    var dt = last === null ? 0 : Math.min(0.1, (now - last) / 1000);
    last = now;
    if (replay) {
      if (playing) {
        t += dt * speed;
        var k = Math.min(replay.frames.length - 1, Math.floor(t * replay.fps + 1e-6));
        if (k !== shown) { pose(replay, k); }
        if (k >= replay.frames.length - 1) { setPlaying(false); }
      }
    }
    controls.update();
    renderer.render(scene, camera);
    if (replay && document.body.getAttribute("data-replay") !== "drawn") {
      document.body.setAttribute("data-replay", "drawn");
      var r = renderer.domElement.getBoundingClientRect();
      document.body.setAttribute("data-canvas", [Math.round(r.left + window.scrollX),
        Math.round(r.top + window.scrollY), Math.round(r.width), Math.round(r.height)].join(","));
    }
  }

  resize();
  var wanted = decodeURIComponent(window.location.hash.slice(1));  // index.html#gen-4: that contest first
  if (wanted && pick.querySelector('option[value="' + wanted + '"]')) { pick.value = wanted; }
  if (pick.value) { show(pick.value); } else { status.textContent = "no contest to replay"; }
  requestAnimationFrame(frame);
})();
