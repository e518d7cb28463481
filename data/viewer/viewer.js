// shapekit viewer: the interactive part of `shapekit inspect`'s report (docs/inspect.md).
//
// Opens from disk: every data file is a script (data/*.js) that calls SK.receive(key, value), loaded when a
// view first needs it. Arrays come as base64 strings of little-endian Float32 (coordinates) or Uint32
// (indices). Coordinates are the bundle's CAD frame (y pointing down), metres; the scene turns the car
// upright with a rotation of pi about z. SK.state holds what the page shows, for people and for the test.
(function () {
  'use strict';

  var SK = (window.SK = {
    state: { ready: false, view: null, cluster: 0, modes: null, landmark: null, car: null, carLoaded: false },
    data: {},
    problems: [],
  });
  var pending = {};
  var index = null;
  var PALETTE = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#17becf', '#8c564b', '#e377c2',
                 '#7f7f7f', '#bcbd22'];

  // ---- Data ----------------------------------------------------------------------------------------------

  SK.receive = function (key, value) {
    SK.data[key] = value;
    var callbacks = pending[key] || [];
    delete pending[key];
    callbacks.forEach(function (cb) { cb(value); });
  };

  function load(key, file, cb) {
    if (SK.data[key]) { cb(SK.data[key]); return; }
    if (pending[key]) { pending[key].push(cb); return; }
    pending[key] = [cb];
    var s = document.createElement('script');
    s.src = file;
    s.onerror = function () {
      delete pending[key];
      problem('data file ' + file + ' is missing: the report is incomplete (write it again with shapekit inspect)');
    };
    document.head.appendChild(s);
  }

  function bytes(b64) {
    var bin = atob(b64), out = new Uint8Array(bin.length);
    for (var i = 0; i < bin.length; ++i) out[i] = bin.charCodeAt(i);
    return out;
  }
  // The files are little-endian; typed arrays use the machine's order, which is little-endian on every
  // platform browsers run on (checked at start).
  function f32(b64) { return new Float32Array(bytes(b64).buffer); }
  function u32(b64) { return new Uint32Array(bytes(b64).buffer); }

  function problem(text) {
    SK.problems.push(text);
    var p = document.createElement('p');
    p.textContent = text;
    document.getElementById('problems').appendChild(p);
  }

  function el(tag, attrs, children) {
    var e = document.createElement(tag);
    Object.keys(attrs || {}).forEach(function (k) {
      if (k === 'text') e.textContent = attrs[k];
      else if (k === 'onclick') e.addEventListener('click', attrs[k]);
      else e.setAttribute(k, attrs[k]);
    });
    (children || []).forEach(function (c) { e.appendChild(typeof c === 'string' ? document.createTextNode(c) : c); });
    return e;
  }

  function fmt(v, digits) { return v === null || v === undefined ? '\u2013' : Number(v).toFixed(digits); }

  // red (0) → yellow → green (1), as the static pictures' ramp
  function ramp(t) {
    t = Math.max(0, Math.min(1, t));
    return t < 0.5 ? [1, 2 * t, 0.1] : [2 - 2 * t, 0.8 + 0.2 * (1 - t), 0.1];
  }

  // ---- Scene ---------------------------------------------------------------------------------------------

  var renderer, scene, camera, controls, world, raycaster = new THREE.Raycaster(), glCanvas, scatter;
  var CLEAR = 0xffffff;

  function initScene() {
    glCanvas = document.getElementById('gl');
    scatter = document.getElementById('scatter');
    renderer = new THREE.WebGLRenderer({ canvas: glCanvas, antialias: true });
    renderer.setClearColor(CLEAR);
    scene = new THREE.Scene();
    camera = new THREE.PerspectiveCamera(35, 1, 0.01, 1000);
    scene.add(new THREE.HemisphereLight(0xffffff, 0x666677, 0.75));
    var sun = new THREE.DirectionalLight(0xffffff, 0.55);
    sun.position.set(0.3, 1, 0.6);
    camera.add(sun);
    scene.add(camera);
    world = new THREE.Group();
    world.rotation.z = Math.PI;  // CAD frame (y down) → upright
    scene.add(world);
    controls = new THREE.OrbitControls(camera, glCanvas);
    controls.addEventListener('change', render);
    window.addEventListener('resize', resize);
    resize();
  }

  function resize() {
    var stage = document.getElementById('stage'), w = stage.clientWidth, h = stage.clientHeight;
    renderer.setPixelRatio(window.devicePixelRatio || 1);
    renderer.setSize(w, h, false);
    camera.aspect = w / Math.max(1, h);
    camera.updateProjectionMatrix();
    scatter.width = w;
    scatter.height = h;
    if (SK.state.view === 'overview') drawOverview();
    else render();
  }

  function render() { if (renderer) renderer.render(scene, camera); }

  function clearWorld() {
    while (world.children.length) {
      var o = world.children.pop();
      if (o.geometry) o.geometry.dispose();
      if (o.material) o.material.dispose();
    }
  }

  function geometry(positions, faces) {
    var g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(positions, 3));
    g.setIndex(new THREE.BufferAttribute(faces, 1));
    g.computeVertexNormals();
    g.computeBoundingSphere();
    return g;
  }

  function shapeMesh(positions, color) {
    var m = new THREE.Mesh(geometry(positions, SK.faces),
                           new THREE.MeshPhongMaterial({ color: color, side: THREE.DoubleSide, flatShading: true,
                                                         shininess: 10 }));
    world.add(m);
    return m;
  }

  // Frames the camera on `object`: a three-quarter view from the front left, the whole object in sight.
  var framed = null;
  function frame(object, force, extra) {
    object.geometry.computeBoundingSphere();
    var s = object.geometry.boundingSphere.clone();
    s.applyMatrix4(object.matrixWorld);
    s.radius += extra || 0;
    if (!force && framed && framed.key === SK.state.view && Math.abs(framed.radius - s.radius) < 0.5 * s.radius) {
      render();
      return;
    }
    framed = { key: SK.state.view, radius: s.radius };
    var d = s.radius / Math.sin((camera.fov / 2) * Math.PI / 180) * 0.85;
    var dir = new THREE.Vector3(0.75, 0.45, 0.9).normalize();
    camera.position.copy(s.center).addScaledVector(dir, d);
    camera.near = d / 100;
    camera.far = d * 10;
    camera.updateProjectionMatrix();
    controls.target.copy(s.center);
    controls.update();
    render();
  }

  // ---- Views ---------------------------------------------------------------------------------------------

  var panel;
  function setView(view) {
    SK.state.view = view;
    Array.prototype.forEach.call(document.querySelectorAll('#tabs button'), function (b) {
      b.classList.toggle('active', b.getAttribute('data-view') === view);
    });
    glCanvas.style.display = view === 'overview' ? 'none' : 'block';
    scatter.style.display = view === 'overview' ? 'block' : 'none';
    document.getElementById('hover').textContent = '';
    panel.innerHTML = '';
    clearWorld();
    framed = null;
    ({ overview: showOverview, clusters: showClusters, modes: showModes, landmarks: showLandmarks,
       conversions: showConversions })[view]();
  }

  function clusterButtons(onPick) {
    var div = el('div', { class: 'buttons' }, [el('span', { text: 'Cluster ' })]);
    index.clusters.forEach(function (c) {
      div.appendChild(el('button', {
        text: c.index + ' (' + c.members.length + ')',
        class: c.index === SK.state.cluster ? 'active' : '',
        onclick: function () { SK.state.cluster = c.index; onPick(); },
      }));
    });
    return div;
  }

  function withCluster(k, cb) {
    load('cluster/' + k, 'data/cluster_' + k + '.js', function (d) {
      if (!d.meanArray) { d.meanArray = f32(d.mean); d.basisArray = f32(d.basis); }
      cb(d);
    });
  }

  function carName(i) { return index.cars.name[i]; }

  // Clusters: the mean shape, the member table.
  function showClusters() {
    var k = SK.state.cluster, c = index.clusters[k];
    panel.appendChild(clusterButtons(function () { setView('clusters'); }));
    panel.appendChild(el('h2', { text: 'Cluster ' + k + ': mean shape of ' + c.members.length + ' cars' }));
    panel.appendChild(el('p', { class: 'note', text: c.components + ' PCA components, explained variance ' +
      c.variance_ratio.map(function (r) { return (100 * r).toFixed(1) + '%'; }).join(' ') +
      '; mean leave-one-out error ' + fmt(c.loo_mm, 1) + ' mm.' }));
    if (c.members.length === 1)
      panel.appendChild(el('p', { class: 'problem', text: 'One member: the mean is that car, there is no mode.' }));
    var t = el('table', {}, [el('tr', {}, ['car', 'IoU', 'Chamfer (mm)', 'LOO (mm)', 'flipped', 'self-int.'].map(
      function (h) { return el('th', { text: h }); }))]);
    c.members.forEach(function (i) {
      var cars = index.cars;
      var row = el('tr', { class: 'clickable', title: 'open in Conversions' }, [
        el('td', { text: cars.name[i] + (cars.file[i] ? '' : ' (mesh missing)') }), el('td', { text: fmt(cars.iou[i], 3) }),
        el('td', { text: fmt(cars.chamfer_mm[i], 1) }), el('td', { text: fmt(cars.loo_mm[i], 1) }),
        el('td', { text: fmt(cars.flipped_faces[i], 0) }), el('td', { text: fmt(cars.self_intersections[i], 0) })]);
      row.addEventListener('click', function () { openCar(i); });
      t.appendChild(row);
    });
    panel.appendChild(t);
    withCluster(k, function (d) {
      if (SK.state.view !== 'clusters' || SK.state.cluster !== k) return;
      frame(shapeMesh(d.meanArray.slice(), 0xc8b496));
    });
  }

  // Modes: a slider per component, −3σ..+3σ, blended here from the bundle's basis:
  //   V = mean + Σ_i (s_i σ_i) B_i,  s_i the slider (in σ), σ_i = sqrt(variance_i).
  function showModes() {
    var k = SK.state.cluster, c = index.clusters[k];
    panel.appendChild(clusterButtons(function () { setView('modes'); }));
    panel.appendChild(el('h2', { text: 'Cluster ' + k + ': modes (mean + s\u00b7\u03c3\u00b7B, s in \u03c3)' }));
    SK.state.modes = { cluster: k, sigma: new Array(c.components).fill(0) };
    if (c.components === 0) {
      panel.appendChild(el('p', { class: 'problem', text: 'This cluster has no PCA component (' +
        (c.members.length === 1 ? 'one member' : 'its members do not vary') + '): nothing to slide.' }));
    }
    withCluster(k, function (d) {
      if (SK.state.view !== 'modes' || SK.state.cluster !== k) return;
      var mesh = shapeMesh(d.meanArray.slice(), 0xc8b496), pos = mesh.geometry.attributes.position;
      var n3 = d.meanArray.length;
      function blend() {
        var s = SK.state.modes.sigma, out = pos.array;
        for (var j = 0; j < n3; ++j) out[j] = d.meanArray[j];
        for (var i = 0; i < c.components; ++i) {
          var w = s[i] * c.sigma[i];
          if (w === 0) continue;
          for (var jj = 0, off = i * n3; jj < n3; ++jj) out[jj] += w * d.basisArray[off + jj];
        }
        pos.needsUpdate = true;
        mesh.geometry.computeVertexNormals();
        mesh.geometry.computeBoundingSphere();
        SK.state.modes.blends = (SK.state.modes.blends || 0) + 1;
        render();
      }
      for (var i = 0; i < c.components; ++i) (function (i) {
        var input = el('input', { type: 'range', min: -3, max: 3, step: 0.05, value: 0, id: 'mode' + i });
        var out = el('output', { text: '0.00\u03c3' });
        input.addEventListener('input', function () {
          SK.state.modes.sigma[i] = Number(input.value);
          out.textContent = Number(input.value).toFixed(2) + '\u03c3';
          blend();
        });
        panel.appendChild(el('div', { class: 'slider' }, [
          el('label', { for: 'mode' + i, text: 'mode ' + (i + 1) }), input, out]));
        // B_i is a unit vector over all 3n coordinates: 1σ moves the vertices by σ/√n (RMS).
        panel.appendChild(el('div', { class: 'note', text: '1\u03c3 moves the vertices by ' +
          (1000 * c.sigma[i] / Math.sqrt(n3 / 3)).toFixed(1) + ' mm (RMS); explains ' +
          (100 * c.variance_ratio[i]).toFixed(1) + '% of the variance' }));
      })(i);
      panel.appendChild(el('p', {}, [el('button', { text: 'reset', onclick: function () { setView('modes'); } })]));
      // Framed so that any one mode at ±3σ stays in the picture.
      var reach = 0;
      for (var m = 0; m < c.components; ++m) {
        var far = 0;
        for (var v = 0; v < n3; v += 3) {
          var o = m * n3 + v, b = d.basisArray;
          far = Math.max(far, Math.sqrt(b[o] * b[o] + b[o + 1] * b[o + 1] + b[o + 2] * b[o + 2]));
        }
        reach = Math.max(reach, 3 * c.sigma[m] * far);
      }
      frame(mesh, true, reach);
      SK.modePositions = function () { return Array.prototype.slice.call(pos.array); };
    });
  }

  // Landmarks: all of them on the mean of a cluster or on one member; hover or click for the vote table.
  function showLandmarks() {
    var k = SK.state.cluster, c = index.clusters[k], kp = index.keypoints;
    panel.appendChild(clusterButtons(function () { SK.state.landmarkShape = 'mean'; setView('landmarks'); }));
    var select = el('select', {}, [el('option', { value: 'mean', text: 'mean shape of cluster ' + k })]);
    c.members.forEach(function (i) {
      if (index.cars.file[i]) select.appendChild(el('option', { value: String(i), text: carName(i) }));
    });
    select.value = SK.state.landmarkShape || 'mean';
    if (select.value === '') select.value = 'mean';
    select.addEventListener('change', function () { SK.state.landmarkShape = select.value; setView('landmarks'); });
    panel.appendChild(el('p', {}, ['Shape: ', select]));
    var info = el('div', { id: 'landmark-info' }, [el('p', { class: 'note', text:
      'Hover over a landmark for its name; click it for its vote table. Colour: confidence, red 0 to green 1.' })]);
    panel.appendChild(info);
    SK.state.landmark = { selected: null, partner: null, hovered: null, shape: select.value };

    function draw(positions) {
      if (SK.state.view !== 'landmarks') return;
      var mesh = shapeMesh(positions, 0xd2d2d2);
      var r = mesh.geometry.boundingSphere.radius * 0.018;
      var ball = new THREE.SphereBufferGeometry(r, 12, 8);
      var spheres = kp.landmark.map(function (v, j) {
        var col = ramp(kp.confidence.length ? kp.confidence[j] : 0.5);
        var s = new THREE.Mesh(ball, new THREE.MeshLambertMaterial({ color: new THREE.Color(col[0], col[1], col[2]) }));
        s.position.set(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]);
        s.userData.keypoint = j;
        s.userData.baseColor = s.material.color.clone();
        world.add(s);
        return s;
      });
      var topPoints = null;
      SK.landmarkSpheres = spheres;

      function pick(ev) {
        var rect = glCanvas.getBoundingClientRect();
        var p = new THREE.Vector2(((ev.clientX - rect.left) / rect.width) * 2 - 1,
                                  -((ev.clientY - rect.top) / rect.height) * 2 + 1);
        raycaster.setFromCamera(p, camera);
        var hits = raycaster.intersectObjects([mesh].concat(spheres));
        return hits.length && hits[0].object !== mesh ? hits[0].object.userData.keypoint : null;
      }
      function partnerOf(j) {
        for (var q = 0; q < kp.flip_pairs.length; ++q) {
          if (kp.flip_pairs[q][0] === j) return kp.flip_pairs[q][1];
          if (kp.flip_pairs[q][1] === j) return kp.flip_pairs[q][0];
        }
        return null;
      }
      function name(j) { return j === null ? '' : '#' + j + ' ' + (kp.names[j] || ''); }
      function paint() {
        var st = SK.state.landmark;
        spheres.forEach(function (s, j) {
          var sel = j === st.selected, par = j === st.partner, hov = j === st.hovered;
          s.material.color.copy(sel ? new THREE.Color(0x1040ff) : par ? new THREE.Color(0xff20c0) : s.userData.baseColor);
          s.scale.setScalar(sel || par ? 1.8 : hov ? 1.4 : 1);
        });
        render();
      }
      function select(j) {
        var st = SK.state.landmark;
        st.selected = j;
        st.partner = j === null ? null : partnerOf(j);
        if (topPoints) { world.remove(topPoints); topPoints.geometry.dispose(); topPoints = null; }
        info.innerHTML = '';
        if (j === null) { paint(); return; }
        var top = kp.top[j];
        var pts = new Float32Array(3 * top.length), cols = new Float32Array(3 * top.length);
        var maxVotes = Math.max(1, top[0][1]);
        top.forEach(function (t, q) {
          pts.set([positions[3 * t[0]], positions[3 * t[0] + 1], positions[3 * t[0] + 2]], 3 * q);
          var col = ramp(t[1] / maxVotes);
          cols.set(col, 3 * q);
        });
        var g = new THREE.BufferGeometry();
        g.setAttribute('position', new THREE.BufferAttribute(pts, 3));
        g.setAttribute('color', new THREE.BufferAttribute(cols, 3));
        topPoints = new THREE.Points(g, new THREE.PointsMaterial({ size: 9, sizeAttenuation: false,
                                                                   vertexColors: THREE.VertexColors, depthTest: false }));
        topPoints.renderOrder = 2;
        world.add(topPoints);
        info.appendChild(el('h2', { text: 'Keypoint ' + name(j) }));
        info.appendChild(el('p', { text: 'Landmark vertex ' + kp.landmark[j] + '; confidence ' +
          (kp.confidence.length ? kp.confidence[j].toFixed(2) : '\u2013') + '; votes ' + kp.votes[j] +
          ', margin over the runner-up ' + kp.margin[j] + '; labelled on ' + kp.cars_labelled[j] + ' cars.' }));
        info.appendChild(el('p', {}, st.partner === null ? ['No left/right partner in this bundle.'] : [
          el('span', { class: 'swatch', style: 'background:#ff20c0' }), 'Partner: ' + name(st.partner) +
          ' (vertex ' + kp.landmark[st.partner] + ')']));
        var t = el('table', { id: 'top-table' }, [el('tr', {}, ['rank', 'vertex', 'votes'].map(function (h) {
          return el('th', { text: h }); }))]);
        top.forEach(function (row, q) {
          t.appendChild(el('tr', {}, [el('td', { text: String(q + 1) }), el('td', { text: String(row[0]) }),
                                      el('td', { text: String(row[1]) })]));
        });
        info.appendChild(el('p', { class: 'note', text: 'The vertices that competed (shown as dots, coloured by ' +
          'votes relative to the winner):' }));
        info.appendChild(t);
        paint();
      }
      SK.selectLandmark = select;
      var down = null;
      glCanvas.onpointerdown = function (ev) { down = [ev.clientX, ev.clientY]; };
      glCanvas.onpointerup = function (ev) {
        if (SK.state.view !== 'landmarks' || !down) return;
        var moved = Math.abs(ev.clientX - down[0]) + Math.abs(ev.clientY - down[1]);
        down = null;
        if (moved < 4) { var j = pick(ev); if (j !== null) select(j); }
      };
      glCanvas.onpointermove = function (ev) {
        if (SK.state.view !== 'landmarks') return;
        var j = pick(ev);
        if (j !== SK.state.landmark.hovered) {
          SK.state.landmark.hovered = j;
          document.getElementById('hover').textContent = j === null ? '' : name(j) +
            (kp.confidence.length ? ', confidence ' + kp.confidence[j].toFixed(2) : '');
          paint();
        }
      };
      // Page coordinates of a keypoint's sphere when it is the nearest thing under them, else null.
      SK.landmarkScreen = function (j) {
        var v = spheres[j].getWorldPosition(new THREE.Vector3()).project(camera);
        var rect = glCanvas.getBoundingClientRect();
        var x = rect.left + (v.x + 1) / 2 * rect.width, y = rect.top + (1 - v.y) / 2 * rect.height;
        return pick({ clientX: x, clientY: y }) === j ? { x: x, y: y } : null;
      };
      frame(mesh, true);
    }

    if (select.value === 'mean') withCluster(k, function (d) { draw(d.meanArray.slice()); });
    else withCar(Number(select.value), function (d) { draw(d.VArray.slice()); });
  }

  function withCar(i, cb) {
    load('car/' + i, 'data/car_' + i + '.js', function (d) {
      if (!d.VArray) {
        d.VArray = f32(d.V);
        d.distArray = d.distance !== null ? f32(d.distance) : null;
        d.flippedArray = u32(d.flipped);
        d.selfArray = d.self_intersecting !== null ? u32(d.self_intersecting) : null;
      }
      cb(d);
    });
  }

  function openCar(i) {
    SK.state.car = i;
    setView('conversions');
  }

  function percentile(a, q) {
    var s = Array.prototype.slice.call(a).sort(function (x, y) { return x - y; });
    return s.length ? s[Math.min(s.length - 1, Math.floor(q * s.length))] : 0;
  }

  // Faces of a list as a mesh of their own, drawn over the car in one colour.
  function faceOverlay(positions, list, color) {
    var idx = new Uint32Array(3 * list.length);
    for (var q = 0; q < list.length; ++q) idx.set(SK.faces.subarray(3 * list[q], 3 * list[q] + 3), 3 * q);
    var m = new THREE.Mesh(geometry(positions, idx), new THREE.MeshBasicMaterial({
      color: color, side: THREE.DoubleSide, polygonOffset: true, polygonOffsetFactor: -2, polygonOffsetUnits: -2 }));
    m.renderOrder = 1;
    world.add(m);
    return m;
  }

  // Conversions: the converted mesh coloured by its distance to the CAD's outer surface, over the CAD.
  function showConversions() {
    var cars = index.cars;
    if (SK.state.car === null) SK.state.car = cars.file.indexOf(true);
    var i = SK.state.car;
    var list = el('datalist', { id: 'car-names' });
    cars.name.forEach(function (n) { list.appendChild(el('option', { value: n })); });
    var search = el('input', { list: 'car-names', placeholder: 'car name', size: 24 });
    search.addEventListener('change', function () {
      var j = cars.name.indexOf(search.value);
      if (j >= 0) openCar(j);
    });
    var prev = el('button', { text: '\u25c0', onclick: function () { openCar((i + cars.name.length - 1) % cars.name.length); } });
    var next = el('button', { text: '\u25b6', onclick: function () { openCar((i + 1) % cars.name.length); } });
    panel.appendChild(el('p', { class: 'buttons' }, [prev, next, ' ', search, list]));
    SK.state.carLoaded = false;
    if (i < 0) { panel.appendChild(el('p', { class: 'problem', text: 'No car of this bundle has a mesh.' })); return; }
    panel.appendChild(el('h2', { text: cars.name[i] + ' (cluster ' + fmt(cars.cluster[i], 0) + ')' }));
    panel.appendChild(el('p', { text: 'IoU ' + fmt(cars.iou[i], 3) + ', Chamfer ' + fmt(cars.chamfer_mm[i], 1) +
      ' mm, LOO ' + fmt(cars.loo_mm[i], 1) + ' mm.' }));
    if (!cars.file[i]) {
      panel.appendChild(el('p', { class: 'problem', text: 'The converted mesh of this car is missing from the bundle.' }));
      return;
    }
    withCar(i, function (d) {
      if (SK.state.view !== 'conversions' || SK.state.car !== i) return;
      var positions = d.VArray.slice();
      var mesh = shapeMesh(positions, 0xffffff), n = positions.length / 3;
      var colors = new Float32Array(3 * n), scale = 0;
      if (d.distArray) {
        scale = Math.max(0.005, percentile(d.distArray, 0.95));
        for (var v = 0; v < n; ++v) colors.set(ramp(1 - d.distArray[v] / scale), 3 * v);
      } else colors.fill(0.75);
      mesh.geometry.setAttribute('color', new THREE.BufferAttribute(colors, 3));
      mesh.material.vertexColors = THREE.VertexColors;
      mesh.material.needsUpdate = true;
      var flipped = faceOverlay(positions, d.flippedArray, 0xff00ff);
      var selfInt = d.selfArray ? faceOverlay(positions, d.selfArray, 0x000000) : null;
      var cad = null;
      if (d.cad) {
        cad = new THREE.Mesh(geometry(f32(d.cad.V), u32(d.cad.F)), new THREE.MeshLambertMaterial({
          color: 0x8899bb, transparent: true, opacity: 0.3, depthWrite: false, side: THREE.DoubleSide }));
        cad.renderOrder = 3;
        world.add(cad);
      }
      function toggle(label, obj, on) {
        var box = el('input', { type: 'checkbox' });
        box.checked = on;
        if (obj) obj.visible = on;
        box.disabled = !obj;
        box.addEventListener('change', function () { obj.visible = box.checked; render(); });
        return el('label', {}, [box, label + ' ']);
      }
      panel.appendChild(el('p', {}, [toggle('converted mesh', mesh, true), toggle('CAD (translucent)', cad, true),
                                     toggle('flipped faces', flipped, true), toggle('self-intersecting', selfInt, true)]));
      if (d.distArray) {
        var mean = 0, max = 0;
        for (var q = 0; q < n; ++q) { mean += d.distArray[q]; max = Math.max(max, d.distArray[q]); }
        mean /= n;
        panel.appendChild(el('p', {}, ['Distance of each vertex to the CAD\u2019s outer surface: mean ' +
          (1000 * mean).toFixed(1) + ' mm, max ' + (1000 * max).toFixed(1) + ' mm.']));
        var legend = el('canvas', { class: 'legend', width: 200, height: 10 });
        var ctx = legend.getContext('2d');
        for (var x = 0; x < 200; ++x) {
          var c = ramp(1 - x / 199);
          ctx.fillStyle = 'rgb(' + c.map(function (u) { return Math.round(255 * u); }).join(',') + ')';
          ctx.fillRect(x, 0, 1, 10);
        }
        panel.appendChild(el('p', {}, ['0 ', legend, ' ' + (1000 * scale).toFixed(0) + ' mm (95th percentile) and beyond']));
      } else {
        panel.appendChild(el('p', { class: 'problem', text: 'The CAD file of this car is missing: no distances, no overlay.' }));
      }
      panel.appendChild(el('p', {}, [el('span', { class: 'swatch', style: 'background:#f0f' }),
        d.flippedArray.length + ' faces flipped against the template (folded); ',
        el('span', { class: 'swatch', style: 'background:#000' }),
        (d.selfArray ? d.selfArray.length + ' faces in a self-intersection.' : 'self-intersections not tested (not a manifold mesh).')]));
      if (d.cad) panel.appendChild(el('p', { class: 'note', text: 'CAD: ' + d.cad.vertices + ' vertices, ' +
        d.cad.faces + ' faces, ' + u32(d.cad.outer_faces).length + ' of them on the outer surface.' }));
      frame(mesh, true);
      SK.state.carLoaded = true;
    });
  }

  // Overview: every car at its first two PCA coordinates (all converted meshes), coloured by cluster.
  var overviewPoints = [];
  function drawOverview() {
    var ctx = scatter.getContext('2d'), w = scatter.width, h = scatter.height, xy = index.cars.xy;
    ctx.fillStyle = '#fff';
    ctx.fillRect(0, 0, w, h);
    var x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
    for (var i = 0; i < xy.length / 2; ++i) {
      if (xy[2 * i] === null) continue;
      x0 = Math.min(x0, xy[2 * i]); x1 = Math.max(x1, xy[2 * i]);
      y0 = Math.min(y0, xy[2 * i + 1]); y1 = Math.max(y1, xy[2 * i + 1]);
    }
    var m = 40, sx = (w - 2 * m) / Math.max(1e-9, x1 - x0), sy = (h - 2 * m) / Math.max(1e-9, y1 - y0);
    var s = Math.min(sx, sy);
    ctx.strokeStyle = '#ccc';
    ctx.strokeRect(m / 2, m / 2, w - m, h - m);
    ctx.fillStyle = '#556';
    ctx.font = '12px sans-serif';
    ctx.fillText('PCA coordinate 1 \u2192', w / 2 - 50, h - 8);
    ctx.save(); ctx.translate(12, h / 2 + 50); ctx.rotate(-Math.PI / 2); ctx.fillText('PCA coordinate 2 \u2192', 0, 0); ctx.restore();
    overviewPoints = [];
    var r = index.cars.name.length > 500 ? 2.5 : 5;
    var rect = scatter.getBoundingClientRect();
    for (i = 0; i < xy.length / 2; ++i) {
      if (xy[2 * i] === null) continue;
      var px = w / 2 + (xy[2 * i] - (x0 + x1) / 2) * s, py = h / 2 - (xy[2 * i + 1] - (y0 + y1) / 2) * s;
      var k = index.cars.cluster[i];
      ctx.fillStyle = k === null ? '#000' : PALETTE[k % PALETTE.length];
      ctx.beginPath();
      ctx.arc(px, py, r, 0, 2 * Math.PI);
      ctx.fill();
      if (xy.length / 2 <= 60) ctx.fillText(index.cars.name[i], px + r + 2, py + 4);
      overviewPoints.push({ car: i, x: px * rect.width / w, y: py * rect.height / h });
    }
    SK.state.overviewDrawn = overviewPoints.length;
  }

  function nearestPoint(ev) {
    var rect = scatter.getBoundingClientRect(), x = ev.clientX - rect.left, y = ev.clientY - rect.top;
    var best = null, bd = 64;  // within 8 px
    overviewPoints.forEach(function (p) {
      var d = (p.x - x) * (p.x - x) + (p.y - y) * (p.y - y);
      if (d < bd) { bd = d; best = p; }
    });
    return best;
  }

  function showOverview() {
    var ov = index.overview, cars = index.cars;
    panel.appendChild(el('h2', { text: cars.name.length + ' cars in ' + index.clusters.length + ' clusters' }));
    panel.appendChild(el('p', { text: ov.method + ' (explained variance ' + ov.variance_ratio.map(function (r) {
      return (100 * r).toFixed(1) + '%'; }).join(', ') + '). Click a car to open it in Conversions.' }));
    index.clusters.forEach(function (c) {
      panel.appendChild(el('div', {}, [el('span', { class: 'swatch', style: 'background:' + PALETTE[c.index % PALETTE.length] }),
        'cluster ' + c.index + ': ' + c.members.length + ' cars']));
    });
    drawOverview();
    scatter.onmousemove = function (ev) {
      var p = nearestPoint(ev);
      document.getElementById('hover').textContent = p ? cars.name[p.car] + ' (cluster ' + fmt(cars.cluster[p.car], 0) +
        ', IoU ' + fmt(cars.iou[p.car], 3) + ')' : '';
    };
    scatter.onclick = function (ev) { var p = nearestPoint(ev); if (p) openCar(p.car); };
    // Page coordinates of a car's point, for the test.
    SK.overviewPoint = function (i) {
      var rect = scatter.getBoundingClientRect();
      for (var q = 0; q < overviewPoints.length; ++q)
        if (overviewPoints[q].car === i) return { x: rect.left + overviewPoints[q].x, y: rect.top + overviewPoints[q].y };
      return null;
    };
  }

  // Pixels of the 3D canvas that differ from the background, from a fresh frame.
  SK.canvasStats = function () {
    render();
    var gl = renderer.getContext(), w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
    var px = new Uint8Array(4 * w * h);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    var drawn = 0;
    for (var q = 0; q < px.length; q += 4) if (px[q] !== 255 || px[q + 1] !== 255 || px[q + 2] !== 255) ++drawn;
    return { width: w, height: h, drawn: drawn };
  };
  SK.setView = setView;
  SK.openCar = openCar;

  // ---- Start ---------------------------------------------------------------------------------------------

  function start(idx) {
    index = idx;
    SK.index = idx;
    SK.faces = u32(idx.faces);
    document.getElementById('bundle').textContent = idx.bundle + ' \u2014 shapekit ' + idx.version + ', ' + idx.created;
    idx.problems.forEach(problem);
    if (new Uint8Array(new Uint32Array([1]).buffer)[0] !== 1)
      problem('this machine is big-endian: the viewer reads its little-endian data files wrongly');
    panel = document.getElementById('panel');
    initScene();
    Array.prototype.forEach.call(document.querySelectorAll('#tabs button'), function (b) {
      b.addEventListener('click', function () { setView(b.getAttribute('data-view')); });
    });
    var hash = location.hash.replace('#', '').split('/');
    if (hash[0] === 'car' && hash.length > 1) openCar(Number(hash[1]));
    else if (['overview', 'clusters', 'modes', 'landmarks', 'conversions'].indexOf(hash[0]) >= 0) {
      if (hash.length > 1) SK.state.cluster = Math.min(Number(hash[1]) || 0, idx.clusters.length - 1);
      setView(hash[0]);
    } else setView('overview');
    SK.state.ready = true;
  }

  window.addEventListener('DOMContentLoaded', function () { load('index', 'data/index.js', start); });
})();
