// The assemble plan viewer: steps through an assemble-plan/1 plan with three.js (Debian's
// libjs-three r111, global THREE, and its examples/js OrbitControls). Static page: the plan and
// the meshes come from plan-data.js (window.ASSEMBLE_PLAN), so it works from file:// as well as
// from a web server, offline. Each step draws the tool that holds the part (the plan's gripper
// or suction cup, as the planner models it), moving with it; a grasp with a press
// (contact.press) draws the fingers up to the path index where the part is released, and from
// there the gripper's pusher that presses it home.
(function () {
  'use strict';

  const COLORS = {
    moving: 0xe8711a,
    assembled: 0x6f8fb3,
    waiting: 0x8a8f94,
    contact: 0xff3b3b,
    path: 0xffd166,
    table: 0x3a4047,
    holder: 0x9c8052,
    gripper: 0xb4b9bf,  // fingers and palm, semi-transparent
    cup: 0x7fb3e6,      // the suction cup's body
    stem: 0x9aa0a6,     // its stem and flange
    regrasp: 0x9b7fd4,  // where a regrasp puts the part down (a ghost), and its turn
  };
  // The panel's words for a part's resting_status (others: 'on the table').
  const RESTS = {
    'in a holder': 'in a holder (rack or slot, not modelled): alone it tips over',
    'marginally stable': 'on the table, marginally stable',
    'no stable face': 'on the table, not stable alone',
    'outside workspace': 'on the table, beyond the workspace radius',
  };

  function fail(message) {
    const box = document.getElementById('error');
    box.textContent = message;
    box.style.display = 'block';
    console.error(message);
  }

  function matrixFromPose(pose) {  // 4x4 row-major nested array
    const m = new THREE.Matrix4();
    m.set(pose[0][0], pose[0][1], pose[0][2], pose[0][3],
          pose[1][0], pose[1][1], pose[1][2], pose[1][3],
          pose[2][0], pose[2][1], pose[2][2], pose[2][3],
          0, 0, 0, 1);
    return m;
  }

  function decompose(pose) {
    const p = new THREE.Vector3(), q = new THREE.Quaternion(), s = new THREE.Vector3();
    matrixFromPose(pose).decompose(p, q, s);
    return { p: p, q: q };
  }

  function finiteNumbers(values) {
    return values.every(function (x) { return typeof x === 'number' && Number.isFinite(x); });
  }
  function isVector(a) { return Array.isArray(a) && a.length === 3 && finiteNumbers(a); }
  function isPose(pose) {
    return Array.isArray(pose) && pose.length >= 3 &&
        pose.slice(0, 3).every(function (row) {
          return Array.isArray(row) && row.length === 4 && finiteNumbers(row);
        });
  }

  // ---- the tools, as the planner models them (src/assemble/contact) ----
  // Each solid: {solid, shape: 'box' | 'cylinder', size [x, y, z] (box) or radius and length
  // (cylinder, along its local z), position and quaternion in the part frame}. null when the
  // plan lacks what the tool needs (an older plan: then only the markers are drawn).

  // contact::TangentSetBack: how far a pad's inner face stands back from its contact along the
  // closing axis x so that the pad's corners (reach_y, reach_z from the contact) clear the
  // contact's tangent plane by the standoff.
  function tangentSetBack(normal, x, y, z, reachY, reachZ, standoff) {
    const cosTheta = Math.max(Math.abs(x.dot(normal)), 1e-3);
    return (standoff + reachY * Math.abs(y.dot(normal)) + reachZ * Math.abs(z.dot(normal))) /
        cosTheta;
  }

  // contact::GripperBoxes: finger 0, finger 1 and the palm for a grasp, from the plan's gripper
  // (resolved lengths) and the contact's points, outward normals and gripper_pose (X_PG).
  function gripperSolids(contact, g) {
    if (!g || !isPose(contact.gripper_pose) || !Array.isArray(contact.points) ||
        contact.points.length !== 2 || !contact.points.every(isVector) ||
        !Array.isArray(contact.normals) || contact.normals.length !== 2 ||
        !contact.normals.every(isVector)) {
      return null;
    }
    const lengths = [g.pad_width, g.pad_height, g.finger_thickness, g.finger_length,
                     g.palm_thickness, g.max_opening, g.standoff];
    if (!finiteNumbers(lengths)) return null;
    const X = matrixFromPose(contact.gripper_pose);
    const x = new THREE.Vector3(), y = new THREE.Vector3(), z = new THREE.Vector3();
    X.extractBasis(x, y, z);
    const origin = new THREE.Vector3().setFromMatrixPosition(X);
    const p0 = new THREE.Vector3().fromArray(contact.points[0]);
    const p1 = new THREE.Vector3().fromArray(contact.points[1]);
    const n0 = new THREE.Vector3().fromArray(contact.normals[0]);
    const n1 = new THREE.Vector3().fromArray(contact.normals[1]);
    const halfW = g.pad_width / 2, halfH = g.pad_height / 2;
    // A pad offset: the contacts lie this far from the pads' centres (G's origin) in y and z.
    const offset = p0.clone().add(p1).multiplyScalar(0.5).sub(origin);
    const reachY = halfW + Math.abs(y.dot(offset));
    const reachZ = halfH + Math.abs(z.dot(offset));
    const setBack = function (n) { return tangentSetBack(n, x, y, z, reachY, reachZ, g.standoff); };
    // G's origin off the contacts' midpoint along x: the pad on that side bridges a concave
    // surface and stands twice that further back.
    let shift = -x.dot(offset);
    if (Math.abs(shift) < 1e-6 * g.standoff) shift = 0;
    const halfWidth = p0.distanceTo(p1) / 2;
    const inner0 = -shift - halfWidth - setBack(n0) - 2 * Math.max(0, -shift);
    const inner1 = -shift + halfWidth + setBack(n1) + 2 * Math.max(0, shift);
    const t = g.finger_thickness;
    const tip = halfH;
    const base = halfH - g.finger_length;
    const palmHalf = Math.max(g.max_opening / 2, -inner0, inner1) + t;
    const q = new THREE.Quaternion().setFromRotationMatrix(X);
    const box = function (solid, lo, hi) {  // lo, hi: corners in G
      const centre = new THREE.Vector3((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2,
                                       (lo[2] + hi[2]) / 2).applyMatrix4(X);
      return { solid: solid, shape: 'box', size: [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]],
               position: centre, quaternion: q.clone() };
    };
    const solids = [box('finger', [inner0 - t, -halfW, base], [inner0, halfW, tip]),
                    box('finger', [inner1, -halfW, base], [inner1 + t, halfW, tip]),
                    box('palm', [-palmHalf, -halfW, base - g.palm_thickness],
                        [palmHalf, halfW, base])];
    const valid = solids.every(function (b) {
      return finiteNumbers(b.size) && b.size.every(function (v) { return v > 0; });
    });
    return valid ? solids : null;
  }

  // contact::SuctionSolids: the cup body, the stem and the flange, cylinders along −z of the cup
  // frame C (cup_pose, X_PC: origin at the contact, z into the part), one after the other from
  // compliance + standoff behind the contact.
  function suctionSolids(contact, cup) {
    if (!cup || !isPose(contact.cup_pose)) return null;
    const lengths = [cup.cup_radius, cup.cup_height, cup.compliance, cup.stem_radius,
                     cup.stem_length, cup.flange_radius, cup.flange_thickness, cup.standoff];
    if (!finiteNumbers(lengths)) return null;
    const X = matrixFromPose(contact.cup_pose);
    const q = new THREE.Quaternion().setFromRotationMatrix(X);
    const along = function (solid, begin, radius, length) {
      return { solid: solid, shape: 'cylinder', radius: radius, length: length,
               position: new THREE.Vector3(0, 0, -(begin + length / 2)).applyMatrix4(X),
               quaternion: q.clone() };
    };
    const body = cup.compliance + cup.standoff;
    const stem = body + cup.cup_height;
    const flange = stem + cup.stem_length;
    const solids = [along('cup', body, cup.cup_radius, cup.cup_height),
                    along('stem', stem, cup.stem_radius, cup.stem_length),
                    along('flange', flange, cup.flange_radius, cup.flange_thickness)];
    const valid = solids.every(function (c) { return c.radius > 0 && c.length > 0; });
    return valid ? solids : null;
  }

  // A grasp's press (contact.press): the gripper lets go at path index `from` and its pusher
  // presses the part home along path[from ..]. {from, point, normal (unit), force, length}, or
  // null when the contact has none or any field is bad (then the grasp holds the whole path).
  function pressOf(contact, pathLength) {
    const press = contact && contact.kind === 'grasp' ? contact.press : null;
    if (!press || typeof press !== 'object' || !Number.isInteger(press.from) || press.from < 0 ||
        press.from >= pathLength || !isVector(press.point) || !isVector(press.normal) ||
        !isVector(press.force) || typeof press.length !== 'number' ||
        !Number.isFinite(press.length) || press.length < 0) {
      return null;
    }
    const normal = new THREE.Vector3().fromArray(press.normal);
    if (!(normal.length() > 0) || !(new THREE.Vector3().fromArray(press.force).length() > 0)) {
      return null;
    }
    return { from: press.from, point: press.point, normal: normal.normalize().toArray(),
             force: press.force, length: press.length };
  }

  // contact::PusherPose and PusherShape: the pusher, a cylinder of pusher_radius and
  // pusher_length along the outward normal, from standoff to standoff + pusher_length behind
  // the point. null when the plan's gripper lacks its lengths.
  function pusherSolids(point, normal, g) {
    if (!g || !finiteNumbers([g.pusher_radius, g.pusher_length, g.standoff]) ||
        !(g.pusher_radius > 0) || !(g.pusher_length > 0)) {
      return null;
    }
    const n = new THREE.Vector3().fromArray(normal).normalize();
    return [{ solid: 'pusher', shape: 'cylinder', radius: g.pusher_radius,
              length: g.pusher_length,
              position: new THREE.Vector3().fromArray(point)
                  .add(n.clone().multiplyScalar(g.standoff + g.pusher_length / 2)),
              quaternion: new THREE.Quaternion().setFromUnitVectors(
                  new THREE.Vector3(0, 0, 1), n) }];
  }

  // The suction cup a contact uses: plan.suction_cups[contact.cup] (plans before the cup
  // changer had one "suction" object), or undefined.
  function cupOf(contact, plan) {
    if (Array.isArray(plan.suction_cups)) return plan.suction_cups[contact.cup || 0];
    return plan.suction;
  }

  // The tool that holds a step, or null: {tool: 'gripper' | 'suction', solids, cup}.
  function toolFor(contact, plan) {
    if (!contact) return null;
    if (contact.kind === 'grasp') {
      const solids = gripperSolids(contact, plan.gripper);
      return solids ? { tool: 'gripper', solids: solids } : null;
    }
    if (contact.kind === 'suction') {
      const cup = cupOf(contact, plan);
      const solids = suctionSolids(contact, cup);
      return solids ? { tool: 'suction', solids: solids, cup: cup } : null;
    }
    return null;
  }

  function fmt(x, digits) {
    if (x === undefined || x === null || Number.isNaN(x)) return '–';
    return Number(x).toPrecision(digits || 3);
  }

  function main() {
    const data = window.ASSEMBLE_PLAN;
    if (!data || !data.plan) return fail('plan-data.js is missing or holds no plan');
    if (typeof THREE === 'undefined') return fail('three.min.js did not load');
    const plan = data.plan;
    const parts = plan.assembly.parts;
    const partById = {};
    parts.forEach(function (p) { partById[p.id] = p; });
    const up = new THREE.Vector3().fromArray(plan.assembly.up || [0, 0, 1]).normalize();
    document.getElementById('title').textContent =
        (plan.assembly.name || 'assembly') + ' — ' + plan.steps.length + ' steps (' +
        (plan.units || 'unknown') + ')';

    // ---- scene ----
    const container = document.getElementById('view');
    let renderer;
    try {
      renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    } catch (e) {
      return fail('WebGL is not available: ' + e.message);
    }
    renderer.setPixelRatio(window.devicePixelRatio || 1);
    renderer.setSize(container.clientWidth, container.clientHeight);
    renderer.setClearColor(0x1e2226);
    container.appendChild(renderer.domElement);
    const scene = new THREE.Scene();
    scene.add(new THREE.HemisphereLight(0xffffff, 0x404850, 0.75));
    const sun = new THREE.DirectionalLight(0xffffff, 0.6);
    scene.add(sun);

    // ---- meshes, one per part ----
    const objects = {};  // id -> {mesh, centroid (part frame), assembled {p,q}, resting {p,q}}
    const worldBox = new THREE.Box3();
    parts.forEach(function (part) {
      const m = data.meshes[part.id];
      if (!m) return fail('no mesh for part ' + part.id);
      const geometry = new THREE.BufferGeometry();
      geometry.setAttribute('position', new THREE.Float32BufferAttribute(m.positions, 3));
      geometry.setIndex(m.indices);
      geometry.computeVertexNormals();
      geometry.computeBoundingBox();
      const material = new THREE.MeshStandardMaterial({
        color: COLORS.assembled, metalness: 0.1, roughness: 0.65, transparent: true, opacity: 1,
        flatShading: true,
        side: THREE.DoubleSide });
      const mesh = new THREE.Mesh(geometry, material);
      mesh.matrixAutoUpdate = true;
      scene.add(mesh);
      const centroid = geometry.boundingBox.getCenter(new THREE.Vector3());
      const assembled = decompose(part.assembled_pose);
      const resting = decompose(part.resting_pose || part.assembled_pose);
      objects[part.id] = { mesh: mesh, centroid: centroid, assembled: assembled, resting: resting };
      [assembled, resting].forEach(function (pose) {
        const b = geometry.boundingBox.clone().applyMatrix4(
            new THREE.Matrix4().compose(pose.p, pose.q, new THREE.Vector3(1, 1, 1)));
        worldBox.union(b);
      });
    });
    const size = worldBox.getSize(new THREE.Vector3()).length();
    const center = worldBox.getCenter(new THREE.Vector3());

    // Table: the plane through the blueprint's lowest point, normal to up.
    let tableHeight = Infinity;
    parts.forEach(function (part) {
      const m = data.meshes[part.id];
      const X = matrixFromPose(part.assembled_pose);
      const v = new THREE.Vector3();
      for (let i = 0; i < m.positions.length; i += 3) {
        v.set(m.positions[i], m.positions[i + 1], m.positions[i + 2]).applyMatrix4(X);
        tableHeight = Math.min(tableHeight, v.dot(up));
      }
    });
    const table = new THREE.Mesh(
        new THREE.PlaneBufferGeometry(1.6 * size, 1.6 * size),
        new THREE.MeshStandardMaterial({ color: COLORS.table, roughness: 1, metalness: 0,
                                         side: THREE.DoubleSide }));
    table.quaternion.setFromUnitVectors(new THREE.Vector3(0, 0, 1), up);
    const centerOnTable = center.clone().sub(up.clone().multiplyScalar(center.dot(up) - tableHeight))
        .sub(up.clone().multiplyScalar(1e-3 * size));
    table.position.copy(centerOnTable);
    scene.add(table);
    const grid = new THREE.GridHelper(1.6 * size, 16, 0x59626b, 0x4a525a);
    grid.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), up);
    grid.position.copy(centerOnTable).add(up.clone().multiplyScalar(5e-4 * size));
    scene.add(grid);

    // A part that waits "in a holder" (it would tip over alone: a thin panel on its edge) gets a
    // block round the bottom of its resting pose, to show that something keeps it upright (the
    // plan does not say what; a rack or slot).
    parts.forEach(function (part) {
      if (part.resting_status !== 'in a holder') return;
      const o = objects[part.id];
      const box = o.mesh.geometry.boundingBox;
      const upInPart = up.clone().applyQuaternion(o.resting.q.clone().inverse());
      const axes = ['x', 'y', 'z'];
      let vertical = 0;
      axes.forEach(function (a, i) {
        if (Math.abs(upInPart[a]) > Math.abs(upInPart[axes[vertical]])) vertical = i;
      });
      const lo = box.min.clone(), hi = box.max.clone();
      const extent = box.getSize(new THREE.Vector3());
      const height = extent[axes[vertical]];
      const thin = Math.min.apply(null, axes.filter(function (a, i) { return i !== vertical; })
          .map(function (a) { return extent[a]; }));
      axes.forEach(function (a, i) {
        if (i === vertical) return;
        lo[a] -= thin + 0.01 * height;
        hi[a] += thin + 0.01 * height;
      });
      // The bottom fifth, on whichever end of the vertical axis is down.
      const a = axes[vertical];
      if (upInPart[a] > 0) hi[a] = box.min[a] + 0.2 * height;
      else lo[a] = box.max[a] - 0.2 * height;
      const holder = new THREE.Mesh(
          new THREE.BoxBufferGeometry(hi.x - lo.x, hi.y - lo.y, hi.z - lo.z),
          new THREE.MeshStandardMaterial({ color: COLORS.holder, roughness: 0.9, metalness: 0,
                                           transparent: true, opacity: 0.55 }));
      const centre = lo.clone().add(hi).multiplyScalar(0.5);
      holder.position.copy(centre.applyQuaternion(o.resting.q).add(o.resting.p));
      holder.quaternion.copy(o.resting.q);
      scene.add(holder);
      if (!document.getElementById('holder-key')) {
        const key = document.createElement('span');
        key.id = 'holder-key';
        key.style.background = '#' + COLORS.holder.toString(16).padStart(6, '0');
        const legend = document.getElementById('legend');
        legend.appendChild(key);
        legend.appendChild(document.createTextNode('holder'));
      }
    });

    // ---- camera ----
    const camera = new THREE.PerspectiveCamera(40, container.clientWidth / container.clientHeight,
                                               1e-3 * size, 100 * size);
    camera.up.copy(up);
    const side = new THREE.Vector3(1, 0, 0);
    if (Math.abs(side.dot(up)) > 0.9) side.set(0, 1, 0);
    side.sub(up.clone().multiplyScalar(side.dot(up))).normalize();
    const other = new THREE.Vector3().crossVectors(up, side);
    const viewDir = side.clone().multiplyScalar(1).add(other.clone().multiplyScalar(-1.2))
        .add(up.clone().multiplyScalar(0.9)).normalize();
    const distance = 0.5 * size / Math.sin(0.5 * camera.fov * Math.PI / 180) * 1.05;
    camera.position.copy(center).add(viewDir.multiplyScalar(distance));
    sun.position.copy(camera.position).add(up.clone().multiplyScalar(size));
    const controls = new THREE.OrbitControls(camera, renderer.domElement);
    controls.target.copy(center);
    controls.update();

    // ---- contact markers, the tool and the path line (built once per step) ----
    const markerRadius = 0.012 * size;
    let overlay = new THREE.Group();
    scene.add(overlay);
    const toolMaterials = {
      gripper: new THREE.MeshStandardMaterial({
        color: COLORS.gripper, metalness: 0.2, roughness: 0.5, transparent: true, opacity: 0.5,
        depthWrite: false, side: THREE.DoubleSide }),
      cup: new THREE.MeshStandardMaterial({
        color: COLORS.cup, metalness: 0.05, roughness: 0.6, transparent: true, opacity: 0.75,
        depthWrite: false, side: THREE.DoubleSide }),
      stem: new THREE.MeshStandardMaterial({
        color: COLORS.stem, metalness: 0.2, roughness: 0.5, transparent: true, opacity: 0.6,
        depthWrite: false, side: THREE.DoubleSide }),
    };

    // The tool's solids as meshes in the part frame (the group follows the moving part); each
    // mesh's userData.tool says what it is (for the summary in assembleViewer.state()).
    function toolMeshes(tool) {
      return tool.solids.map(function (s) {
        let geometry, material;
        if (s.shape === 'box') {
          geometry = new THREE.BoxBufferGeometry(s.size[0], s.size[1], s.size[2]);
          material = toolMaterials.gripper;
        } else {
          geometry = new THREE.CylinderBufferGeometry(s.radius, s.radius, s.length, 32);
          geometry.rotateX(Math.PI / 2);  // three's cylinders run along y; the tool's along z
          material = s.solid === 'cup' ? toolMaterials.cup
                     : s.solid === 'pusher' ? toolMaterials.gripper : toolMaterials.stem;
        }
        const mesh = new THREE.Mesh(geometry, material);
        mesh.position.copy(s.position);
        mesh.quaternion.copy(s.quaternion);
        mesh.renderOrder = 1;  // after the opaque parts
        mesh.userData.tool = { tool: tool.tool, solid: s.solid, shape: s.shape };
        if (s.shape === 'box') mesh.userData.tool.size = s.size.slice();
        else { mesh.userData.tool.radius = s.radius; mesh.userData.tool.length = s.length; }
        return mesh;
      });
    }

    // A push's force arrow: along the force, ending `gap` short of the point.
    function forceArrow(point, force, gap) {
      const dir = new THREE.Vector3().fromArray(force).normalize();
      const length = 0.15 * size;
      const origin = new THREE.Vector3().fromArray(point)
          .sub(dir.clone().multiplyScalar(length + gap));
      return new THREE.ArrowHelper(dir, origin, length, COLORS.contact, 0.3 * length,
                                   0.15 * length);
    }

    // The markers and the tool of a contact, in the part frame. With a press (pressOf), two
    // groups: 'hold' (the grasp, as without one) and 'press' (the press point, its force arrow
    // and the pusher, drawn as a push's), of which show() draws one.
    function contactGroup(contact, press) {
      if (press) {
        const group = new THREE.Group();
        const hold = contactGroup(contact, null);
        hold.name = 'hold';
        group.add(hold);
        const pressing = new THREE.Group();
        pressing.name = 'press';
        const sphere = new THREE.SphereBufferGeometry(markerRadius, 16, 12);
        const s = new THREE.Mesh(sphere, new THREE.MeshBasicMaterial({ color: COLORS.contact }));
        s.position.fromArray(press.point);
        pressing.add(s);
        pressing.add(forceArrow(press.point, press.force, markerRadius));
        const solids = pusherSolids(press.point, press.normal, plan.gripper);
        if (solids) {
          const pusher = new THREE.Group();
          pusher.name = 'tool';
          toolMeshes({ tool: 'pusher', solids: solids }).forEach(function (mesh) {
            mesh.userData.tool.press = true;
            pusher.add(mesh);
          });
          pressing.add(pusher);
        }
        group.add(pressing);
        return group;
      }
      const group = new THREE.Group();
      if (!contact || !contact.kind || contact.kind === 'none') return group;
      const tool = toolFor(contact, plan);
      // Where the tool is drawn, the marker stays smaller than it (inside the cup, between the
      // pads), so that it does not hide the tool.
      let radius = markerRadius;
      if (tool && tool.tool === 'suction') radius = Math.min(radius, 0.3 * tool.cup.cup_radius);
      if (tool && tool.tool === 'gripper') radius = Math.min(radius, 0.3 * plan.gripper.pad_width);
      const material = new THREE.MeshBasicMaterial({ color: COLORS.contact });
      const sphere = new THREE.SphereBufferGeometry(radius, 16, 12);
      const points = (contact.kind === 'grasp' ? contact.points : [contact.point]) || [];
      points.filter(isVector).forEach(function (p) {
        const s = new THREE.Mesh(sphere, material);
        s.position.fromArray(p);
        group.add(s);
      });
      if (contact.kind === 'grasp' && points.length === 2 && points.every(isVector)) {
        const line = new THREE.BufferGeometry().setFromPoints(
            points.map(function (p) { return new THREE.Vector3().fromArray(p); }));
        group.add(new THREE.Line(line, new THREE.LineBasicMaterial({ color: COLORS.contact })));
      } else if (contact.kind === 'push' && isVector(contact.force) && isVector(contact.point)) {
        group.add(forceArrow(contact.point, contact.force, radius));
      }
      if (tool) {
        const solids = new THREE.Group();
        solids.name = 'tool';
        toolMeshes(tool).forEach(function (mesh) { solids.add(mesh); });
        group.add(solids);
      }
      return group;
    }

    // The legend names the tools the plan draws.
    const drawn = {};
    plan.steps.forEach(function (step) {
      const tool = toolFor(step.contact, plan);
      if (tool) drawn[tool.tool] = true;
    });
    [['gripper', COLORS.gripper, 'gripper'], ['suction', COLORS.cup, 'suction cup']].forEach(
        function (entry) {
          if (!drawn[entry[0]]) return;
          const key = document.createElement('span');
          key.id = entry[0] + '-key';
          key.style.background = '#' + entry[1].toString(16).padStart(6, '0');
          const legend = document.getElementById('legend');
          legend.appendChild(key);
          legend.appendChild(document.createTextNode(entry[2]));
        });

    // Path sampling: poses with cumulative arc length of the part's centroid (plus a rotation term).
    function preparePath(step) {
      const o = objects[step.part];
      const poses = step.path.map(decompose);
      const lengths = [0];
      for (let i = 1; i < poses.length; ++i) {
        const a = o.centroid.clone().applyQuaternion(poses[i - 1].q).add(poses[i - 1].p);
        const b = o.centroid.clone().applyQuaternion(poses[i].q).add(poses[i].p);
        const turn = 2 * Math.acos(Math.min(1, Math.abs(poses[i - 1].q.dot(poses[i].q))));
        lengths.push(lengths[i - 1] + a.distanceTo(b) + 0.05 * size * turn + 1e-12);
      }
      return { poses: poses, lengths: lengths, total: lengths[lengths.length - 1] };
    }
    const prepared = plan.steps.map(preparePath);

    // Where the animation is along step k's path at t in [0, 1]: between poses i - 1 and i, a
    // fraction u of the way (i = 1, u = 0 on a one-pose path).
    function pathAt(k, t) {
      const path = prepared[k];
      if (path.poses.length === 1) return { i: 1, u: 0 };
      const s = Math.max(0, Math.min(1, t)) * path.total;
      let i = 1;
      while (i < path.lengths.length - 1 && path.lengths[i] < s) ++i;
      const span = path.lengths[i] - path.lengths[i - 1];
      return { i: i, u: span > 0 ? (s - path.lengths[i - 1]) / span : 1 };
    }

    // The path index (fractional) at t, and whether step k's press (if any) is on there: from
    // index press.from to the end.
    function pathIndexAt(k, t) {
      const at = pathAt(k, t);
      return at.i - 1 + at.u;
    }
    function pressingAt(k, t) {
      return presses[k] !== null && pathIndexAt(k, t) >= presses[k].from - 1e-9;
    }

    function poseAt(k, t) {
      const path = prepared[k];
      if (path.poses.length === 1) return path.poses[0];
      const at = pathAt(k, t), i = at.i, u = at.u;
      const a = path.poses[i - 1], b = path.poses[i];
      const q = new THREE.Quaternion();
      THREE.Quaternion.slerp(a.q, b.q, q, u);
      return { p: a.p.clone().lerp(b.p, u), q: q };
    }

    // ---- state ----
    const stepCount = plan.steps.length;  // viewer steps: 0 = blueprint, k = plan step k - 1
    let current = 0, progress = 1, playing = false;
    const order = plan.sequence;
    const stepOverlays = [];  // per plan step: {markers, path}, built when first shown
    const presses = plan.steps.map(function (step) {  // per plan step: pressOf or null
      return pressOf(step.contact, step.path.length);
    });

    // A regrasp (step.regrasp): a ghost of the part where it is put down to be picked again, with
    // the hold that turned it there, and the turn's path.
    function regraspGroup(step) {
      const group = new THREE.Group();
      const o = objects[step.part];
      const at = decompose(step.regrasp.placement);
      const ghost = new THREE.Mesh(o.mesh.geometry, new THREE.MeshStandardMaterial({
        color: COLORS.regrasp, transparent: true, opacity: 0.45, depthWrite: false }));
      ghost.position.copy(at.p);
      ghost.quaternion.copy(at.q);
      group.add(ghost);
      const held = contactGroup(step.regrasp.contact, null);
      held.position.copy(at.p);
      held.quaternion.copy(at.q);
      held.traverse(function (node) { if (node.userData && node.userData.tool) node.userData.tool.regrasp = true; });
      group.add(held);
      const turn = (step.regrasp.path || []).map(decompose).map(function (x) {
        return o.centroid.clone().applyQuaternion(x.q).add(x.p);
      });
      if (turn.length > 1) {
        group.add(new THREE.Line(new THREE.BufferGeometry().setFromPoints(turn),
                                 new THREE.LineBasicMaterial({ color: COLORS.regrasp })));
      }
      group.name = 'regrasp';
      return group;
    }

    function place(id, pose, color, opacity) {
      const o = objects[id];
      o.mesh.position.copy(pose.p);
      o.mesh.quaternion.copy(pose.q);
      o.mesh.material.color.setHex(color);
      o.mesh.material.opacity = opacity;
      o.mesh.material.depthWrite = opacity >= 1;
      o.mesh.visible = true;
    }

    function show(step, t) {
      current = Math.max(0, Math.min(stepCount, step));
      progress = Math.max(0, Math.min(1, t));
      scene.remove(overlay);
      overlay = new THREE.Group();
      scene.add(overlay);
      const label = function (id, text) { document.getElementById(id).textContent = text; };
      if (current === 0) {
        parts.forEach(function (p) { place(p.id, objects[p.id].assembled, COLORS.assembled, 1); });
        label('step-label', 'blueprint (target)');
        label('part-label', 'all ' + parts.length + ' parts');
        ['static-label', 'contact-label', 'quality-label', 'path-label', 'rest-label'].forEach(
            function (id) { label(id, '–'); });
      } else {
        const k = current - 1;
        const step = plan.steps[k];
        order.forEach(function (id, index) {
          if (index < k) place(id, objects[id].assembled, COLORS.assembled, 1);
          else if (index > k) place(id, objects[id].resting, COLORS.waiting, 0.45);
        });
        const pose = poseAt(k, progress);
        place(step.part, pose, COLORS.moving, 1);
        // The markers and the tool, in the part frame, follow the moving part.
        if (!stepOverlays[k]) {
          const o = objects[step.part];
          const line = new THREE.BufferGeometry().setFromPoints(prepared[k].poses.map(function (x) {
            return o.centroid.clone().applyQuaternion(x.q).add(x.p);
          }));
          stepOverlays[k] = {
            markers: contactGroup(step.contact, presses[k]),
            path: new THREE.Line(line, new THREE.LineBasicMaterial({ color: COLORS.path })),
            regrasp: step.regrasp ? regraspGroup(step) : null,
          };
        }
        if (stepOverlays[k].regrasp) overlay.add(stepOverlays[k].regrasp);
        const markers = stepOverlays[k].markers;
        const press = presses[k];
        // With a press: the grasp before path index press.from, the pusher from there on.
        const pressing = pressingAt(k, progress);
        markers.traverse(function (node) {
          if (node.name === 'tool') node.visible = toolsShown();
          else if (node.name === 'hold') node.visible = !pressing;
          else if (node.name === 'press') node.visible = pressing;
        });
        markers.position.copy(pose.p);
        markers.quaternion.copy(pose.q);
        overlay.add(markers);
        overlay.add(stepOverlays[k].path);
        const c = step.contact || {};
        label('step-label', current + ' of ' + stepCount);
        label('part-label', step.part);
        label('static-label', step.static.length ? step.static.join(', ') : 'nothing (base part)');
        label('contact-label', c.kind === 'grasp' ? (press ? 'two-finger grasp, then a press'
                                                           : 'two-finger grasp')
                               : c.kind === 'suction' ? 'suction cup'
                               : c.kind === 'push' ? 'push point' : 'none');
        label('quality-label', c.kind === 'grasp' ? 'ε = ' + fmt(c.quality) +
                                   (press ? ('; press ' + fmt(press.length) + ' ' +
                                             (plan.units || '')).trimEnd() : '')
                               : c.kind === 'suction' ? 'utilisation ' + fmt(c.utilisation)
                               : c.kind === 'push' ? 'residual ' + fmt(c.residual) : '–');
        label('path-label', step.path.length + ' poses, length ' + fmt(step.path_length) + ' ' +
              (plan.units || ''));
        const info = partById[step.part] || {};
        label('rest-label', (RESTS[info.resting_status] || 'on the table') +
              (step.regrasp ? '; regrasped: turned onto another face at its spot (' +
                              (step.regrasp.contact && step.regrasp.contact.kind === 'suction'
                                   ? 'suction cup' : 'two-finger grasp') + '), then picked again'
                            : ''));
      }
      slider.value = String(current);
      document.getElementById('step-count').textContent = current + ' / ' + stepCount;
      render();
    }

    function render() { renderer.render(scene, camera); }

    // The "tool" checkbox hides the gripper or cup (to see the contacts behind it).
    const toolBox = document.getElementById('show-tools');
    function toolsShown() { return !toolBox || toolBox.checked; }
    if (toolBox) toolBox.addEventListener('change', function () { show(current, progress); });

    // ---- controls ----
    const slider = document.getElementById('step-slider');
    slider.max = String(stepCount);
    slider.addEventListener('input', function () { playing = false; updatePlay(); show(+slider.value, 1); });
    document.getElementById('prev').addEventListener('click', function () {
      playing = false; updatePlay(); show(current - 1, 1);
    });
    document.getElementById('next').addEventListener('click', function () {
      playing = false; updatePlay(); show(current + 1, 1);
    });
    const playButton = document.getElementById('play');
    function updatePlay() { playButton.textContent = playing ? 'pause' : 'play'; }
    playButton.addEventListener('click', function () {
      playing = !playing;
      if (playing && current >= stepCount && progress >= 1) show(0, 1);
      if (playing && current > 0 && progress >= 1 && current < stepCount) show(current + 1, 0);
      updatePlay();
    });
    controls.addEventListener('change', render);
    window.addEventListener('resize', function () {
      camera.aspect = container.clientWidth / container.clientHeight;
      camera.updateProjectionMatrix();
      renderer.setSize(container.clientWidth, container.clientHeight);
      render();
    });

    // Playback: each step takes 2.5 s, the blueprint 1 s.
    let last = null;
    function tick(time) {
      if (playing && last !== null) {
        const dt = (time - last) / 1000;
        if (current === 0) {
          show(1, 0);
        } else {
          const t = progress + dt / 2.5;
          if (t >= 1) {
            if (current < stepCount) show(current + 1, 0);
            else { show(current, 1); playing = false; updatePlay(); }
          } else {
            show(current, t);
          }
        }
      }
      last = time;
      requestAnimationFrame(tick);
    }
    requestAnimationFrame(tick);

    // ---- start: ?step=K&t=T picks the first view (used for snapshots) ----
    const query = new URLSearchParams(window.location.search);
    const startStep = query.has('step') ? parseInt(query.get('step'), 10) : 0;
    const startT = query.has('t') ? parseFloat(query.get('t')) : 1;
    show(Number.isFinite(startStep) ? startStep : 0, Number.isFinite(startT) ? startT : 1);

    // A small API for tests and scripts: state().tools lists the tool solids drawn now (tool,
    // solid, shape, size or radius and length, the mesh's extent, part-frame and world pose,
    // visible; a press's pusher has press: true); state().press, for a step with a press, says
    // where it starts (from), where the animation is (path_index) and whether it is on
    // (pressing), else null.
    window.assembleViewer = {
      stepCount: stepCount,
      show: show,
      state: function () {
        const poses = {};
        parts.forEach(function (p) {
          const m = objects[p.id].mesh;
          poses[p.id] = { position: m.position.toArray(), quaternion: m.quaternion.toArray() };
        });
        // The tool drawn now: one entry per solid, part frame and world (a regrasp's hold, drawn at
        // its placement, in regrasp_tools).
        const tools = [], regraspTools = [];
        overlay.updateMatrixWorld(true);
        overlay.traverse(function (node) {
          if (!node.userData || !node.userData.tool) return;
          const entry = JSON.parse(JSON.stringify(node.userData.tool));
          if (!node.geometry.boundingBox) node.geometry.computeBoundingBox();
          entry.extent = node.geometry.boundingBox.getSize(new THREE.Vector3()).toArray();
          entry.position = node.position.toArray();
          entry.quaternion = node.quaternion.toArray();
          entry.world_position = node.getWorldPosition(new THREE.Vector3()).toArray();
          entry.world_quaternion = node.getWorldQuaternion(new THREE.Quaternion()).toArray();
          let visible = true;
          node.traverseAncestors(function (a) { if (!a.visible) visible = false; });
          entry.visible = visible && node.visible;
          (entry.regrasp ? regraspTools : tools).push(entry);
        });
        const k = current - 1, press = k >= 0 ? presses[k] : null;
        return { step: current, t: progress, poses: poses, tools: tools,
                 regrasp_tools: regraspTools,
                 press: press ? { from: press.from, path_index: pathIndexAt(k, progress),
                                  pressing: pressingAt(k, progress) } : null };
      },
    };
    document.body.dataset.ready = '1';
    document.title = 'assemble plan: ' + (plan.assembly.name || '') + ' (ready)';
  }

  try {
    main();
  } catch (e) {
    fail('viewer error: ' + (e && e.stack ? e.stack : e));
  }
})();
