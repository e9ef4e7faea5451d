// Browser test of the plan viewer: Debian's Chromium driven by npm playwright-core.
// usage: node viewer_browser_test.js PLAN_DIR [SCREENSHOT_DIR]
// Checks: the page loads from file:// with no console errors, the canvas is not blank, the step
// controls change what is drawn, the last step shows every part at its assembled pose, and each
// grasp or suction step draws its tool (the gripper's fingers and palm, the cup, its stem and
// flange) where the planner puts it, moving with the part; also on pages made from the plan:
// one with both a grasp and a suction step, one without the plan's "gripper" and "suction"
// objects (an older plan: markers only), and one with grasps that end in a press
// (contact.press: the fingers up to path index `from`, the pusher from there on) and with bad
// press fields (drawn as if there were no press).
'use strict';
const path = require('path');
const fs = require('fs');
const os = require('os');

let chromium;
try {
  ({ chromium } = require('playwright-core'));
} catch (e) {
  console.log('SKIP: npm playwright-core is not installed (npm install playwright-core)');
  process.exit(77);
}
const executablePath = process.env.CHROMIUM || '/usr/bin/chromium';
if (!fs.existsSync(executablePath)) {
  console.log(`SKIP: ${executablePath} not found (apt-get install chromium)`);
  process.exit(77);
}

const planDir = path.resolve(process.argv[2] || '.');
const shots = path.resolve(process.argv[3] || planDir);
const plan = JSON.parse(fs.readFileSync(path.join(planDir, 'plan.json'), 'utf8'));

function fail(message) {
  console.error('FAIL: ' + message);
  process.exitCode = 1;
}

// ---- small vector helpers (no three.js here: the expectations are computed independently) ----
const add = (a, b) => a.map((v, i) => v + b[i]);
const sub = (a, b) => a.map((v, i) => v - b[i]);
const scale = (a, s) => a.map((v) => v * s);
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const norm = (a) => Math.sqrt(dot(a, a));
const dist = (a, b) => norm(sub(a, b));
// Rotates v by the unit quaternion q = [x, y, z, w] (three.js order).
function rotate(q, v) {
  const [x, y, z, w] = q;
  const t = scale([y * v[2] - z * v[1], z * v[0] - x * v[2], x * v[1] - y * v[0]], 2);
  return add(add(v, scale(t, w)), [y * t[2] - z * t[1], z * t[0] - x * t[2], x * t[1] - y * t[0]]);
}
// Column `c` and the translation of a 4x4 row-major pose.
const column = (pose, c) => [pose[0][c], pose[1][c], pose[2][c]];

// The plan's suction cup for a contact: suction_cups[contact.cup].
function cupOf(plan, contact) {
  return Array.isArray(plan.suction_cups) ? plan.suction_cups[contact.cup || 0] : undefined;
}

// What the viewer must draw for a step's contact: 'gripper', 'suction' or null (markers only).
function expectedTool(plan, contact) {
  if (contact && contact.kind === 'grasp' && plan.gripper && contact.gripper_pose) return 'gripper';
  if (contact && contact.kind === 'suction' && cupOf(plan, contact) && contact.cup_pose) {
    return 'suction';
  }
  return null;
}

// A step's press (contact.press, a grasp's only) when every field of it is good, else null (the
// viewer then draws the grasp along the whole path).
function pressOf(step) {
  const c = step.contact || {};
  const p = c.press;
  const isVec = (v) => Array.isArray(v) && v.length === 3 &&
      v.every((x) => typeof x === 'number' && Number.isFinite(x));
  if (c.kind !== 'grasp' || !p || typeof p !== 'object' || !Number.isInteger(p.from) ||
      p.from < 0 || p.from >= step.path.length || !isVec(p.point) || !isVec(p.normal) ||
      !isVec(p.force) || !(norm(p.normal) > 0) || !(norm(p.force) > 0) ||
      typeof p.length !== 'number' || !Number.isFinite(p.length) || p.length < 0) {
    return null;
  }
  return p;
}

// Checks the tool entries of assembleViewer.state() for plan step k against the plan: the
// solids, their sizes, where they sit in the part frame (the planner's contact::GripperBoxes and
// contact::SuctionSolids, checked through the properties that define them) and that they follow
// the moving part. Returns the problems found. (A step with a press: toolProblems below.)
function heldToolProblems(plan, k, state) {
  const step = plan.steps[k];
  const c = step.contact || {};
  const tools = state.tools || [];
  const problems = [];
  const want = expectedTool(plan, c);
  if (want === null) {
    if (tools.length) problems.push(`${tools.length} tool solids drawn for a ${c.kind} contact`);
    return problems;
  }
  const names = tools.map((t) => t.solid).join(',');
  const expectNames = want === 'gripper' ? 'finger,finger,palm' : 'cup,stem,flange';
  if (names !== expectNames || !tools.every((t) => t.tool === want)) {
    problems.push(`${want} step draws [${names}] (${tools.map((t) => t.tool)}), not [${expectNames}]`);
    return problems;
  }
  if (!tools.every((t) => t.visible)) problems.push('the tool is hidden');
  // The meshes' own extents (their geometry, in the solid's frame): a box's size, a cylinder
  // along its z.
  for (const t of tools) {
    const want = t.shape === 'box' ? t.size : [2 * t.radius, 2 * t.radius, t.length];
    const e = t.extent || [];
    if (!(e.length === 3 && want.every((v, i) => Math.abs(e[i] - v) < 1e-6 * (1 + norm(want))))) {
      problems.push(`the ${t.solid}'s mesh is ${e} across, not ${want}`);
    }
  }
  // Each solid follows the part: world = part pose applied to its part-frame pose.
  const part = state.poses[step.part];
  for (const t of tools) {
    const world = add(rotate(part.quaternion, t.position), part.position);
    const tol = 1e-6 * (1 + norm(part.position) + norm(t.position));
    if (!(dist(world, t.world_position) < tol)) {
      problems.push(`the ${t.solid} is ${dist(world, t.world_position)} from where the part carries it`);
    }
  }
  if (want === 'gripper') {
    const g = plan.gripper;
    const X = c.gripper_pose;
    const x = column(X, 0), y = column(X, 1), z = column(X, 2), o = column(X, 3);
    const L = Math.max(g.max_opening, g.finger_length) + norm(o);
    const tol = 1e-6 * L;
    const close = (a, b) => Math.abs(a - b) < tol;
    const inG = (p) => { const d = sub(p, o); return [dot(d, x), dot(d, y), dot(d, z)]; };
    for (const t of tools) {  // each box is aligned with G
      const axes = [[1, 0, 0], [0, 1, 0], [0, 0, 1]].map((e) => rotate(t.quaternion, e));
      if (!(dist(axes[0], x) < 1e-6 && dist(axes[1], y) < 1e-6 && dist(axes[2], z) < 1e-6)) {
        problems.push(`the ${t.solid} is not aligned with the gripper frame`);
      }
    }
    const [f0, f1, palm] = tools;
    const halfH = g.pad_height / 2;
    for (const f of [f0, f1]) {
      if (!(close(f.size[0], g.finger_thickness) && close(f.size[1], g.pad_width) &&
            close(f.size[2], g.finger_length))) {
        problems.push(`a finger is ${f.size}, not ${[g.finger_thickness, g.pad_width, g.finger_length]}`);
      }
      const cg = inG(f.position);  // the tip at +pad_height/2, centred in y
      if (!(close(cg[1], 0) && close(cg[2] + f.size[2] / 2, halfH))) {
        problems.push(`a finger's centre in G is ${cg}: not centred in y or its tip not at pad_height/2`);
      }
    }
    const c0 = inG(f0.position), c1 = inG(f1.position);
    if (!(c0[0] < c1[0])) problems.push('finger 0 is not on the −x side of the closing axis');
    // The pads' inner faces clear each contact's tangent plane by the standoff at the closest of
    // their four corners, were the contact at the pad's farthest corner from it (the set-back
    // allows for |offset| either way: with the pads offset in y or z, the closest corner clears
    // it by that much more); the pad on the side G's origin is shifted to (over a concave spot)
    // stands 2 |shift| further back.
    const inner = [c0[0] + f0.size[0] / 2, c1[0] - f1.size[0] / 2];
    const mid = scale(add(c.points[0], c.points[1]), 0.5);
    let shift = -dot(sub(mid, o), x);
    if (Math.abs(shift) < 1e-6 * g.standoff) shift = 0;
    for (let i = 0; i < 2; ++i) {
      let clearance = Infinity;
      for (const a of [-1, 1]) {
        for (const b of [-1, 1]) {
          const corner = add(add(add(o, scale(x, inner[i])), scale(y, a * g.pad_width / 2)),
                             scale(z, b * halfH));
          clearance = Math.min(clearance, dot(c.normals[i], sub(corner, c.points[i])));
        }
      }
      const n = c.normals[i];
      const cos = Math.abs(dot(x, n));
      const back = 2 * Math.max(0, i === 0 ? -shift : shift);
      const oy = dot(y, sub(c.points[i], o)), oz = dot(z, sub(c.points[i], o));
      const ny = dot(y, n), nz = dot(z, n);
      const want = g.standoff + back * cos + Math.abs(ny * oy) - ny * oy + Math.abs(nz * oz) - nz * oz;
      const grazing = cos < 1e-3;  // TangentSetBack clamps cos θ there: only more clearance
      if (!(clearance > want - tol) || (!grazing && !(Math.abs(clearance - want) < tol))) {
        problems.push(`pad ${i} clears its contact's tangent plane by ${clearance}, not ${want} ` +
                      `(standoff ${g.standoff}, set back ${back} more)`);
      }
    }
    // The palm: behind the fingers, across both.
    const cp = inG(palm.position);
    if (!(close(palm.size[1], g.pad_width) && close(palm.size[2], g.palm_thickness))) {
      problems.push(`the palm is ${palm.size}`);
    }
    if (!(close(cp[1], 0) && close(cp[0], 0) &&
          close(cp[2] + palm.size[2] / 2, halfH - g.finger_length))) {
      problems.push(`the palm's centre in G is ${cp}, not behind the fingers`);
    }
    const span = Math.max(g.max_opening / 2, -inner[0], inner[1]) + g.finger_thickness;
    if (!close(palm.size[0], 2 * span)) problems.push(`the palm is ${palm.size[0]} wide, not ${2 * span}`);
  } else {
    const cup = cupOf(plan, c);
    const n = c.normal;
    const L = cup.stem_length + cup.cup_height + norm(c.point);
    const tol = 1e-6 * L;
    const begin = cup.compliance + cup.standoff;
    const expect = [['cup', cup.cup_radius, cup.cup_height, begin],
                    ['stem', cup.stem_radius, cup.stem_length, begin + cup.cup_height],
                    ['flange', cup.flange_radius, cup.flange_thickness,
                     begin + cup.cup_height + cup.stem_length]];
    tools.forEach((t, i) => {
      const [solid, radius, length, from] = expect[i];
      if (!(Math.abs(t.radius - radius) < tol && Math.abs(t.length - length) < tol)) {
        problems.push(`the ${solid} is r ${t.radius} × ${t.length}, not r ${radius} × ${length}`);
      }
      // Along the outward normal, from `from` to `from + length` behind the contact.
      const centre = add(c.point, scale(n, from + length / 2));
      if (!(dist(t.position, centre) < tol)) {
        problems.push(`the ${solid} is centred ${dist(t.position, centre)} from where the plan puts it`);
      }
      if (!(dist(rotate(t.quaternion, [0, 0, 1]), scale(n, -1)) < 1e-6)) {
        problems.push(`the ${solid}'s axis is not along the contact's normal`);
      }
    });
  }
  return problems;
}

// The panel's contact and quality labels for plan step k.
function expectedLabels(plan, k) {
  const step = plan.steps[k];
  const c = step.contact || {};
  const p = (v) => (v === undefined || v === null || Number.isNaN(v) ? '–' : Number(v).toPrecision(3));
  const press = pressOf(step);
  if (c.kind === 'grasp' && press) {
    return ['two-finger grasp, then a press',
            `ε = ${p(c.quality)}; press ${p(press.length)} ${plan.units || ''}`.trimEnd()];
  }
  if (c.kind === 'grasp') return ['two-finger grasp', 'ε = ' + p(c.quality)];
  if (c.kind === 'suction') return ['suction cup', 'utilisation ' + p(c.utilisation)];
  if (c.kind === 'push') return ['push point', 'residual ' + p(c.residual)];
  return null;
}

// Pixel statistics of the WebGL canvas: how many pixels differ from the background.
const pixelStats = (page) => page.evaluate(() => {
  const c = document.querySelector('#view canvas');
  const copy = document.createElement('canvas');
  copy.width = c.width; copy.height = c.height;
  const ctx = copy.getContext('2d');
  ctx.drawImage(c, 0, 0);
  const d = ctx.getImageData(0, 0, copy.width, copy.height).data;
  let lit = 0, hash = 0;
  for (let i = 0; i < d.length; i += 4) {
    if (Math.abs(d[i] - 0x1e) + Math.abs(d[i + 1] - 0x22) + Math.abs(d[i + 2] - 0x26) > 24) ++lit;
    hash = (hash * 31 + d[i] + 7 * d[i + 1] + 13 * d[i + 2]) >>> 0;
  }
  return { lit: lit / (d.length / 4), hash };
});

// Opens a viewer page and waits until it is ready; console errors go to `errors`.
async function openPage(browser, dir, errors, viewport = { width: 960, height: 640 }) {
  const page = await browser.newPage({ viewport });
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('requestfailed', (r) => errors.push('request failed: ' + r.url()));
  await page.goto('file://' + path.join(dir, 'index.html'));
  await page.waitForFunction(() => document.body.dataset.ready === '1', null, { timeout: 30000 });
  return page;
}

// Every step of `plan` on `page`: the panel's contact and quality labels, and the tool drawn at
// the points `ts` of the path (toolProblems); at the first step of each tool, the "tool" checkbox
// hides it and the picture changes (so the tool is drawn, not only listed). Returns how many
// steps drew each tool. (Each view is a SwiftShader render, a few tenths of a second.)
async function checkSteps(page, plan, name, ts) {
  const drawn = { gripper: 0, suction: 0 };
  const toggled = {};
  for (let k = 0; k < plan.steps.length; ++k) {
    const contact = plan.steps[k].contact;
    let got;
    for (const t of ts) {
      const state = await page.evaluate(([k, t]) => {
        window.assembleViewer.show(k + 1, t);
        const s = window.assembleViewer.state();
        s.labels = ['contact-label', 'quality-label'].map((id) => document.getElementById(id).textContent);
        return s;
      }, [k, t]);
      for (const p of toolProblems(plan, k, state)) fail(`${name} step ${k + 1} at t = ${t}: ${p}`);
      got = state.labels;
    }
    const want = expectedTool(plan, contact);
    if (want) ++drawn[want];
    const labels = expectedLabels(plan, k);
    if (labels) {
      if (got[0] !== labels[0] || got[1] !== labels[1]) {
        fail(`${name} step ${k + 1} (${contact.kind}) panel says "${got.join('", "')}", not "${labels.join('", "')}"`);
      }
    }
    if (want && !toggled[want]) {
      // Somewhere along the path (the tool may be behind other parts at one point of it).
      toggled[want] = true;
      if (!(await page.$('#show-tools'))) {
        fail(`${name}: the page has no "tool" checkbox`);
        continue;
      }
      let changes = 0;
      for (const t of [0.5, 0.25, 0.75, 0, 1]) {
        await page.evaluate(([k, t]) => window.assembleViewer.show(k + 1, t), [k, t]);
        const shown = await pixelStats(page);
        await page.click('#show-tools');
        const state = await page.evaluate(() => window.assembleViewer.state());
        const hidden = await pixelStats(page);
        await page.click('#show-tools');
        const again = await pixelStats(page);
        if (state.tools.some((x) => x.visible)) {
          fail(`${name} step ${k + 1}: the tool checkbox does not hide the ${want}`);
        }
        if (again.hash !== shown.hash) fail(`${name} step ${k + 1}: the ${want} does not come back`);
        if (hidden.hash !== shown.hash) { ++changes; break; }
      }
      if (!changes) fail(`${name} step ${k + 1}: the ${want} does not show in the picture`);
    }
  }
  return drawn;
}

// The part-frame bounding box of a part's mesh in plan-data.js.
function partBox(data, id) {
  const m = data.meshes[id].positions;
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < m.length; i += 3) {
    for (let a = 0; a < 3; ++a) { lo[a] = Math.min(lo[a], m[i + a]); hi[a] = Math.max(hi[a], m[i + a]); }
  }
  return { lo, hi, centre: scale(add(lo, hi), 0.5), diagonal: dist(lo, hi) };
}

const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const unit = (a) => scale(a, 1 / norm(a));
// A 4x4 row-major pose from three axes (columns) and an origin.
const poseOf = (x, y, z, o) => [[x[0], y[0], z[0], o[0]], [x[1], y[1], z[1], o[1]],
                                [x[2], y[2], z[2], o[2]], [0, 0, 0, 1]];

// The plan of `data` (plan-data.js's object) with four more steps, copies of its last (the same
// part and path) held by made-up contacts about the part's bounding box: a grasp with tilted
// normals and the pads offset in y and z, two grasps whose frame is shifted along the closing
// axis, one way and the other (a pad set back over a concave spot), and a suction cup on a
// tilted normal. The viewer draws what the
// plan says (it need not hold); tools the plan lacks are added, scaled to the parts.
function mixedPlan(data) {
  const out = JSON.parse(JSON.stringify(data));
  const plan = out.plan;
  const D = Math.max(...Object.keys(out.meshes).map((id) => partBox(out, id).diagonal));
  if (!plan.gripper) {
    plan.gripper = { max_opening: 0.4 * D, min_opening: 0.01 * D, pad_width: 0.05 * D,
                     pad_height: 0.05 * D, finger_thickness: 0.015 * D, finger_length: 0.25 * D,
                     palm_thickness: 0.04 * D, standoff: 1e-3 * D };
  }
  if (!Array.isArray(plan.suction_cups)) plan.suction_cups = [];
  if (!plan.suction_cups.length) {
    plan.suction_cups.push({ cup_radius: 0.03 * D, cup_height: 0.02 * D, compliance: 0.003 * D,
                     stem_radius: 0.006 * D, stem_length: 0.2 * D, flange_radius: 0.03 * D,
                     flange_thickness: 0.02 * D, standoff: 1e-3 * D, rated_force: 50, mu: 0.5,
                     safety_factor: 2 });
  }
  const last = plan.steps[plan.steps.length - 1];
  const b = partBox(out, last.part);
  const g = plan.gripper;
  // Across the part's x extent at its centre: x the closing axis, approach z tilted off −z.
  const p0 = [b.lo[0], b.centre[1], b.centre[2]], p1 = [b.hi[0], b.centre[1], b.centre[2]];
  const mid = scale(add(p0, p1), 0.5);
  const x = [1, 0, 0], z = unit([0, 0.3, -1]), y = cross(z, x);
  const normals = [unit([-1, 0.15, 0.1]), unit([1, 0.1, -0.15])];
  const offset = [0.2 * g.pad_width, 0.3 * g.pad_height];  // the contacts off the pads' centres
  const grasp = (o) => ({ kind: 'grasp', mu: 0.5, points: [p0, p1], normals, quality: 0.0123,
                          gripper_pose: poseOf(x, y, z, o) });
  const withOffset = sub(sub(mid, scale(y, offset[0])), scale(z, offset[1]));
  // Shifted towards contact 1, and (contacts wider apart than the hand opens, so the palm is
  // wider than the opening too) towards contact 0.
  const shifted = add(mid, scale(x, 0.4 * g.standoff + 0.01 * (p1[0] - p0[0])));
  const w0 = sub(mid, scale(x, 0.6 * g.max_opening)), w1 = add(mid, scale(x, 0.6 * g.max_opening));
  const wide = { kind: 'grasp', mu: 0.5, points: [w0, w1], normals, quality: 0.0123,
                 gripper_pose: poseOf(x, y, z, sub(mid, scale(x, 0.5 * g.standoff))) };
  // On the top of the box, the cup frame's z = −normal.
  const n = unit([0.2, -0.3, 1]);
  const cz = scale(n, -1), cx = unit(cross([0, 1, 0], cz)), cy = cross(cz, cx);
  const p = [b.centre[0], b.centre[1], b.hi[2]];
  const suction = { kind: 'suction', mu: 0.5, point: p, normal: n, quality: 0.37,
                    utilisation: 0.63, cup_pose: poseOf(cx, cy, cz, p) };
  for (const contact of [grasp(withOffset), grasp(shifted), wide, suction]) {
    plan.steps.push(Object.assign(JSON.parse(JSON.stringify(last)), { contact }));
  }
  // The last step is regrasped: put down where it rests, turned, held by the first grasp.
  const regrasped = plan.steps[plan.steps.length - 1];
  const resting = plan.assembly.parts.find((p) => p.id === regrasped.part).resting_pose;
  regrasped.regrasp = { placement: resting, path: [resting, resting],
                        contact: JSON.parse(JSON.stringify(grasp(withOffset))) };
  plan.tools = ['gripper', 'suction'];
  return out;
}

// ---- a grasp, then a press (steps[k].contact.press) ----

// The plan of `data` with more steps, copies of its first grasp step: one with a press from the
// middle of its own path, one with a press on a straight, evenly spaced path made up here (from
// above the part's assembled pose down to it), and copies whose press is bad in one way each
// (and a push with a press, which only a grasp has): these the viewer draws as plain grasps (a
// push). `presses` lists the indices of the good ones, `bad` of the others.
function pressPlan(data) {
  const out = JSON.parse(JSON.stringify(data));
  const plan = out.plan;
  const k = plan.steps.findIndex((step) => expectedTool(plan, step.contact) === 'gripper');
  if (k < 0) return null;
  const base = plan.steps[k];
  const b = partBox(out, base.part);
  const point = [b.centre[0], b.centre[1], b.hi[2]];  // the top of its box, pressed down
  const press = (from, path) => ({
    from, point, normal: [0, 0, 1], force: [0, 0, -2.5],
    length: dist(column(path[from], 3), column(path[path.length - 1], 3)) });
  const copy = (path, contact) => Object.assign(JSON.parse(JSON.stringify(base)), { path, contact });
  const grasp = (p) => Object.assign(JSON.parse(JSON.stringify(base.contact)), { press: p });
  const presses = [], bad = [];
  const own = base.path;
  if (own.length >= 3) {
    presses.push(plan.steps.length);
    plan.steps.push(copy(own, grasp(press(Math.floor((own.length - 1) / 2), own))));
  }
  const assembled = plan.assembly.parts.find((p) => p.id === base.part).assembled_pose;
  const up = plan.assembly.up || [0, 0, 1];
  const n = 9;
  const straight = [];
  for (let i = 0; i < n; ++i) {
    const pose = JSON.parse(JSON.stringify(assembled));
    for (let r = 0; r < 3; ++r) pose[r][3] += up[r] * 0.5 * b.diagonal * (n - 1 - i) / (n - 1);
    straight.push(pose);
  }
  presses.push(plan.steps.length);
  plan.steps.push(copy(straight, grasp(press(5, straight))));
  const good = press(5, straight);
  const broken = [7, 'press', [], null, Object.assign({}, good, { from: 2.5 }),
                  Object.assign({}, good, { from: '5' }), Object.assign({}, good, { from: n }),
                  Object.assign({}, good, { from: -1 }), Object.assign({}, good, { point: [1, 2] }),
                  Object.assign({}, good, { normal: [0, 0, 0] }),
                  Object.assign({}, good, { normal: 'up' }),
                  Object.assign({}, good, { force: ['NaN', 0, 0] }),
                  Object.assign({}, good, { force: [0, 0, 0] }),
                  Object.assign({}, good, { length: null }), Object.assign({}, good, { length: -1 })];
  const noLength = Object.assign({}, good);
  delete noLength.length;
  broken.push(noLength);
  for (const p of broken) {
    bad.push(plan.steps.length);
    plan.steps.push(copy(straight, grasp(p)));
  }
  bad.push(plan.steps.length);
  plan.steps.push(copy(straight, { kind: 'push', mu: 0.5, point, normal: [0, 0, 1],
                                   force: [0, 0, -2.5], residual: 0.01, press: good }));
  return { data: out, presses, bad };
}

// Where the part drawn in `state` is along step k's path, from its pose alone (the viewer
// interpolates the translation linearly between poses): the fractional path indices of the
// path's segments it lies on. Computed here, not read from the viewer.
function indicesOnPath(plan, k, state) {
  const step = plan.steps[k];
  const at = state.poses[step.part].position;
  const points = step.path.map((pose) => column(pose, 3));
  const scaleOf = Math.max(...points.map(norm), 1);
  const found = [];
  for (let i = 1; i < points.length; ++i) {
    const a = points[i - 1], d = sub(points[i], a);
    const dd = dot(d, d);
    if (!(dd > 0)) continue;
    const u = dot(sub(at, a), d) / dd;
    if (u < -1e-9 || u > 1 + 1e-9) continue;
    if (dist(add(a, scale(d, u)), at) < 1e-6 * scaleOf) found.push(i - 1 + Math.min(1, Math.max(0, u)));
  }
  return found;
}

// The pusher of a press in `state` (its tool entries marked press), checked against the plan:
// contact::PusherPose and PusherShape (a cylinder of pusher_radius × pusher_length along the
// outward normal, standoff to standoff + pusher_length behind the point), moving with the part.
function pusherProblems(plan, k, state) {
  const step = plan.steps[k];
  const press = step.contact.press;
  const g = plan.gripper;
  const problems = [];
  const pushers = state.tools.filter((t) => t.press);
  if (!(g.pusher_radius > 0 && g.pusher_length > 0)) {  // an older gripper: no pusher to draw
    return pushers.length ? [`a pusher is drawn with no pusher lengths in the plan`] : [];
  }
  if (pushers.length !== 1 || pushers[0].solid !== 'pusher' || pushers[0].shape !== 'cylinder') {
    return [`the press draws [${pushers.map((t) => t.solid)}], not one cylindrical pusher`];
  }
  const t = pushers[0];
  const tol = 1e-6 * (g.pusher_length + norm(press.point));
  if (!(Math.abs(t.radius - g.pusher_radius) < tol && Math.abs(t.length - g.pusher_length) < tol)) {
    problems.push(`the pusher is r ${t.radius} × ${t.length}, ` +
                  `not r ${g.pusher_radius} × ${g.pusher_length}`);
  }
  const want = [2 * g.pusher_radius, 2 * g.pusher_radius, g.pusher_length];
  if (!(t.extent && want.every((v, i) => Math.abs(t.extent[i] - v) < tol))) {
    problems.push(`the pusher's mesh is ${t.extent} across, not ${want}`);
  }
  const n = unit(press.normal);
  const centre = add(press.point, scale(n, g.standoff + g.pusher_length / 2));
  if (!(dist(t.position, centre) < tol)) {
    problems.push(`the pusher is centred ${dist(t.position, centre)} from where the press puts it`);
  }
  if (!(dist(rotate(t.quaternion, [0, 0, 1]), n) < 1e-6)) {
    problems.push("the pusher's axis is not along the press normal");
  }
  const part = state.poses[step.part];
  const world = add(rotate(part.quaternion, t.position), part.position);
  if (!(dist(world, t.world_position) < tol * (1 + norm(part.position)))) {
    problems.push(`the pusher is ${dist(world, t.world_position)} from where the part carries it`);
  }
  return problems;
}

// Which part of a press step `state` shows: 'hold' before path index `from`, 'press' after it,
// null at it (or where the part's pose does not tell), from the part's pose (indicesOnPath).
function pressPhase(plan, k, state) {
  const from = pressOf(plan.steps[k]).from;
  const at = indicesOnPath(plan, k, state);
  if (at.length && at.every((i) => i > from + 1e-6)) return 'press';
  if (at.length && at.every((i) => i < from - 1e-6)) return 'hold';
  return null;
}

// heldToolProblems, and for a step with a press: before `from` the fingers and palm (checked
// the same way) and no pusher, after it the pusher (pusherProblems) and no fingers.
function toolProblems(plan, k, state) {
  if (!pressOf(plan.steps[k])) return heldToolProblems(plan, k, state);
  if (!indicesOnPath(plan, k, state).length) return ['the part is not on its path'];
  const phase = pressPhase(plan, k, state);
  const problems = [];
  const visible = state.tools.filter((x) => x.visible).map((x) => x.solid).join(',');
  const g = plan.gripper || {};
  if (phase === 'hold') {
    if (plan.gripper && visible !== 'finger,finger,palm') {
      problems.push(`before the press draws [${visible}], not the fingers and the palm`);
    }
    const held = Object.assign({}, state, { tools: state.tools.filter((x) => !x.press) });
    problems.push(...heldToolProblems(plan, k, held));
  } else if (phase === 'press') {
    const want = plan.gripper && g.pusher_radius > 0 && g.pusher_length > 0 ? 'pusher' : '';
    if (visible !== want) problems.push(`while pressing draws [${visible}], not [${want}]`);
    if (plan.gripper) problems.push(...pusherProblems(plan, k, state));
  }
  return problems;
}

// The steps of pressPlan on `page`: at points along each press step's path, before path index
// `from` the grasp's fingers and palm are drawn (and checked as toolProblems does) and the
// pusher is not; from `from` on the pusher is (pusherProblems) and the fingers are not; the
// panel names the press and its length; the tool checkbox hides the pusher. The steps with a
// bad press: a plain grasp (or push), drawn and labelled as without a press. Returns how many
// views were checked before and after `from`.
async function checkPresses(page, made, name) {
  const plan = made.data.plan;
  const counts = { before: 0, after: 0 };
  const view = (k, t) => page.evaluate(([k, t]) => {
    window.assembleViewer.show(k + 1, t);
    const s = window.assembleViewer.state();
    s.labels = ['contact-label', 'quality-label'].map((id) => document.getElementById(id).textContent);
    return s;
  }, [k, t]);
  for (const k of made.presses) {
    const step = plan.steps[k];
    const press = step.contact.press;
    const n = step.path.length;
    // Evenly in t, and about `from` on the straight path (evenly spaced: t = index / (n - 1)).
    const ts = [0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1,
                (press.from - 0.25) / (n - 1), (press.from + 0.25) / (n - 1)];
    const before = [], after = [];
    for (const t of ts) {
      const state = await view(k, t);
      const where = `${name} step ${k + 1} (press from ${press.from} of ${n} poses) at t = ${t.toFixed(3)}`;
      const labels = expectedLabels(plan, k);
      if (!labels[0].endsWith(', then a press')) fail(`${where}: the test's press is not good`);
      if (state.labels[0] !== labels[0] || state.labels[1] !== labels[1]) {
        fail(`${where}: panel says "${state.labels.join('", "')}", not "${labels.join('", "')}"`);
      }
      for (const p of toolProblems(plan, k, state)) fail(`${where}: ${p}`);
      const phase = pressPhase(plan, k, state);
      if (phase === null) continue;  // at `from` or unclear: either may be drawn
      (phase === 'press' ? after : before).push(t);
      if (!state.press || state.press.from !== press.from ||
          state.press.pressing !== (phase === 'press')) {
        fail(`${where}: the viewer's press state is ${JSON.stringify(state.press)}, the part ` +
             `is at path index ${indicesOnPath(plan, k, state).map((i) => i.toFixed(3))}`);
      }
    }
    counts.before += before.length;
    counts.after += after.length;
    if (!before.length || !after.length) {
      fail(`${name} step ${k + 1}: views before the press at t = [${before}], after at [${after}]`);
    }
    // The tool checkbox hides the pusher too, and the picture shows it.
    let changes = 0;
    for (const t of after) {
      await page.evaluate(([k, t]) => window.assembleViewer.show(k + 1, t), [k, t]);
      const shown = await pixelStats(page);
      await page.click('#show-tools');
      const state = await page.evaluate(() => window.assembleViewer.state());
      const hidden = await pixelStats(page);
      await page.click('#show-tools');
      if (state.tools.some((x) => x.visible)) {
        fail(`${name} step ${k + 1}: the tool checkbox does not hide the pusher`);
      }
      if (hidden.hash !== shown.hash) { ++changes; break; }
    }
    if (after.length && !changes) fail(`${name} step ${k + 1}: the pusher does not show in the picture`);
  }
  for (const k of made.bad) {
    const c = plan.steps[k].contact;
    for (const t of [1]) {  // after `from` (each view is a software render)
      const state = await view(k, t);
      const where = `${name} step ${k + 1} (${c.kind}, bad press ${JSON.stringify(c.press)}) at t = ${t}`;
      const labels = expectedLabels(plan, k);
      if (state.labels[0] !== labels[0] || state.labels[1] !== labels[1]) {
        fail(`${where}: panel says "${state.labels.join('", "')}", not "${labels.join('", "')}"`);
      }
      if (state.press !== null && state.press !== undefined) fail(`${where}: the viewer reads a press`);
      for (const p of toolProblems(plan, k, state)) fail(`${where}: ${p}`);
    }
  }
  return counts;
}

// A copy of the viewer page in a new folder with another plan-data.js.
function writePage(dir, data) {
  fs.mkdirSync(dir, { recursive: true });
  for (const name of ['index.html', 'viewer.js', 'three.min.js', 'OrbitControls.js']) {
    fs.copyFileSync(path.join(planDir, name), path.join(dir, name));
  }
  fs.writeFileSync(path.join(dir, 'plan-data.js'),
                   'window.ASSEMBLE_PLAN = ' + JSON.stringify(data) + ';\n');
}

function readPlanData(dir) {
  const text = fs.readFileSync(path.join(dir, 'plan-data.js'), 'utf8');
  const prefix = 'window.ASSEMBLE_PLAN = ';
  const start = text.indexOf(prefix);
  if (start < 0) throw new Error('plan-data.js holds no window.ASSEMBLE_PLAN');
  const body = text.slice(start + prefix.length);
  return JSON.parse(body.slice(0, body.lastIndexOf(';')));
}

// Mean absolute difference of two PNG screenshots' bytes is a poor metric; compare decoded
// pixels through the page instead (canvas readback), see pixelStats above.
(async () => {
  const browser = await chromium.launch({
    executablePath, headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
           '--disable-background-networking', '--disable-component-update', '--disable-sync',
           '--no-first-run', '--allow-file-access-from-files'],
  });
  try {
    const errors = [];
    const page = await openPage(browser, planDir, errors);
    const stepCount = await page.evaluate(() => window.assembleViewer.stepCount);
    if (stepCount !== plan.steps.length) fail(`viewer has ${stepCount} steps, plan ${plan.steps.length}`);

    const blueprint = await pixelStats(page);
    await page.screenshot({ path: path.join(shots, 'browser_blueprint.png') });
    if (!(blueprint.lit > 0.02)) fail(`canvas looks blank (${(100 * blueprint.lit).toFixed(2)} % lit)`);

    // Next step: the picture changes and the panel names the step's part.
    await page.click('#next');
    const first = await pixelStats(page);
    const firstPart = await page.textContent('#part-label');
    if (first.hash === blueprint.hash) fail('the next button did not change the picture');
    if (firstPart !== plan.steps[0].part) fail(`step 1 panel says ${firstPart}, plan ${plan.steps[0].part}`);

    // Slider to a middle step, mid-path.
    if (stepCount >= 2) {
      await page.evaluate(() => window.assembleViewer.show(2, 0.5));
      const mid = await pixelStats(page);
      await page.screenshot({ path: path.join(shots, 'browser_step2.png') });
      if (mid.hash === first.hash) fail('moving to step 2 did not change the picture');
    }

    // The last step, at its end: every part at its assembled pose.
    await page.fill('#step-slider', String(stepCount));
    await page.dispatchEvent('#step-slider', 'input');
    const state = await page.evaluate(() => window.assembleViewer.state());
    if (state.step !== stepCount) fail(`slider went to ${state.step}, not ${stepCount}`);
    for (const part of plan.assembly.parts) {
      const p = state.poses[part.id].position;
      const t = [part.assembled_pose[0][3], part.assembled_pose[1][3], part.assembled_pose[2][3]];
      const d = Math.hypot(p[0] - t[0], p[1] - t[1], p[2] - t[2]);
      if (!(d < 1e-6 * (1 + Math.hypot(...t)))) fail(`part ${part.id} is ${d} from its assembled pose`);
    }
    await page.screenshot({ path: path.join(shots, 'browser_last.png') });

    // A part that waits in a holder: the panel says so at its step, the legend has the holder.
    const heldIndex = plan.steps.findIndex((step) => plan.assembly.parts.some(
        (part) => part.id === step.part && part.resting_status === 'in a holder'));
    if (heldIndex >= 0) {
      await page.evaluate((k) => window.assembleViewer.show(k + 1, 0), heldIndex);
      const rests = await page.textContent('#rest-label');
      if (!rests.includes('holder')) fail(`a held part's step says it rests "${rests}"`);
      if (!(await page.$('#holder-key'))) fail('a plan with a held part has no holder in the legend');
    }

    // Each step's tool and labels, on the plan as it is.
    const drawn = await checkSteps(page, plan, 'plan', [0.5, 1]);

    // Play runs the animation forward.
    await page.evaluate(() => window.assembleViewer.show(0, 1));
    await page.click('#play');
    await page.waitForTimeout(1500);
    const playing = await page.evaluate(() => window.assembleViewer.state());
    if (!(playing.step >= 1)) fail('play did not advance');
    if ((await page.textContent('#play')) !== 'pause') fail('play button does not show pause');

    await page.close();

    // Two pages made from the plan: one with both tools (a grasp and a suction step), and the
    // same without the "gripper" and "suction" objects, as an older plan has (markers only).
    const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'viewer-tools-'));
    let mixedDrawn = null, pressChecked = null;
    try {
      const mixed = mixedPlan(readPlanData(planDir));
      {
        writePage(path.join(tmp, 'mixed'), mixed);
        // Smaller: each view is rendered in software.
        const small = { width: 640, height: 420 };
        const mixedPage = await openPage(browser, path.join(tmp, 'mixed'), errors, small);
        mixedDrawn = await checkSteps(mixedPage, mixed.plan, 'both tools', [0.5]);
        if (!(mixedDrawn.gripper >= 1 && mixedDrawn.suction >= 1)) {
          fail(`the page with both tools drew ${JSON.stringify(mixedDrawn)} tool steps`);
        }
        const legend = await mixedPage.textContent('#legend');
        if (!legend.includes('gripper') || !legend.includes('suction cup')) {
          fail(`the legend of a plan with both tools says "${legend}"`);
        }
        const k = mixed.plan.steps.findIndex((step) => step.contact.kind === 'suction');
        await mixedPage.evaluate((k) => window.assembleViewer.show(k + 1, 0.5), k);
        await mixedPage.screenshot({ path: path.join(shots, 'browser_suction.png') });
        // The regrasp step (mixedPlan's last): the ghost at its placement with the hold that
        // turned it there, and the panel says so; the step's own tool is drawn as before.
        const r = mixed.plan.steps.length - 1;
        const regrasp = await mixedPage.evaluate((r) => {
          window.assembleViewer.show(r + 1, 0.5);
          const state = window.assembleViewer.state();
          return { tools: state.tools.length, regrasp_tools: state.regrasp_tools.length,
                   rest: document.getElementById('rest-label').textContent };
        }, r);
        if (!(regrasp.regrasp_tools >= 1) || !(regrasp.tools >= 1) ||
            !regrasp.rest.includes('regrasped')) {
          fail(`the regrasp step drew ${JSON.stringify(regrasp)}`);
        }
        await mixedPage.close();

        const old = JSON.parse(JSON.stringify(mixed));
        delete old.plan.gripper;
        delete old.plan.suction_cups;
        delete old.plan.tools;
        writePage(path.join(tmp, 'old'), old);
        const oldPage = await openPage(browser, path.join(tmp, 'old'), errors, small);
        const oldDrawn = await checkSteps(oldPage, old.plan, 'older plan', [1]);
        if (oldDrawn.gripper || oldDrawn.suction) fail('an older plan expects tools');
        if ((await oldPage.$('#gripper-key')) || (await oldPage.$('#suction-key'))) {
          fail('the legend of an older plan names a tool');
        }
        await oldPage.close();
      }
      // Grasps that end in a press, and bad presses; then the same without the gripper's
      // pusher lengths (an older plan: the fingers still go at `from`, no pusher is drawn).
      const pressed = pressPlan(readPlanData(planDir));
      if (!pressed) {
        fail('the plan has no grasp step to add a press to');
      } else {
        writePage(path.join(tmp, 'press'), pressed.data);
        const small = { width: 640, height: 420 };
        const pressPage = await openPage(browser, path.join(tmp, 'press'), errors, small);
        pressChecked = await checkPresses(pressPage, pressed, 'press');
        const k = pressed.presses[pressed.presses.length - 1];
        await pressPage.evaluate((k) => window.assembleViewer.show(k + 1, 0.9), k);
        await pressPage.screenshot({ path: path.join(shots, 'browser_press.png') });
        await pressPage.close();

        const noPusher = JSON.parse(JSON.stringify(pressed.data));
        delete noPusher.plan.gripper.pusher_radius;
        delete noPusher.plan.gripper.pusher_length;
        writePage(path.join(tmp, 'press-old'), noPusher);
        const oldPage = await openPage(browser, path.join(tmp, 'press-old'), errors, small);
        for (const [t, pressing] of [[0, false], [1, true]]) {
          const state = await oldPage.evaluate(([k, t]) => {
            window.assembleViewer.show(k + 1, t);
            return window.assembleViewer.state();
          }, [k, t]);
          const where = `press without pusher lengths, step ${k + 1} at t = ${t}`;
          for (const p of toolProblems(noPusher.plan, k, state)) fail(`${where}: ${p}`);
          if (!state.press || state.press.pressing !== pressing) {
            fail(`${where}: the viewer's press state is ${JSON.stringify(state.press)}`);
          }
        }
        await oldPage.close();
      }
    } finally {
      fs.rmSync(tmp, { recursive: true, force: true });
    }

    if (errors.length) fail('console errors:\n  ' + errors.join('\n  '));
    if (!process.exitCode) {
      console.log(`PASS: ${stepCount} steps, ${(100 * blueprint.lit).toFixed(1)} % of the canvas ` +
                  `lit; tools drawn at ${drawn.gripper} grasp and ${drawn.suction} suction steps` +
                  (mixedDrawn ? ` (${mixedDrawn.gripper} and ${mixedDrawn.suction} with both tools)` : '') +
                  (pressChecked ? `; presses: ${pressChecked.before} views before and ` +
                                  `${pressChecked.after} after the release` : ''));
    }
  } finally {
    await browser.close();
  }
})().catch((e) => { fail(String(e && e.stack || e)); });
