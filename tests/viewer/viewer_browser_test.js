// Browser test of the plan viewer: Debian's Chromium driven by npm playwright-core.
// usage: node viewer_browser_test.js PLAN_DIR [SCREENSHOT_DIR]
// Checks: the page loads from file:// with no console errors, the canvas is not blank, the step
// controls change what is drawn, and the last step shows every part at its assembled pose.
'use strict';
const path = require('path');
const fs = require('fs');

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

// Mean absolute difference of two PNG screenshots' bytes is a poor metric; compare decoded
// pixels through the page instead (canvas readback), see pixelStats below.
(async () => {
  const browser = await chromium.launch({
    executablePath, headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
           '--disable-background-networking', '--disable-component-update', '--disable-sync',
           '--no-first-run', '--allow-file-access-from-files'],
  });
  try {
    const page = await browser.newPage({ viewport: { width: 960, height: 640 } });
    const errors = [];
    page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
    page.on('pageerror', (e) => errors.push(String(e)));
    page.on('requestfailed', (r) => errors.push('request failed: ' + r.url()));
    await page.goto('file://' + path.join(planDir, 'index.html'));
    await page.waitForFunction(() => document.body.dataset.ready === '1', null, { timeout: 30000 });
    const stepCount = await page.evaluate(() => window.assembleViewer.stepCount);
    if (stepCount !== plan.steps.length) fail(`viewer has ${stepCount} steps, plan ${plan.steps.length}`);

    // Pixel statistics of the WebGL canvas: how many pixels differ from the background.
    const pixelStats = () => page.evaluate(() => {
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

    const blueprint = await pixelStats();
    await page.screenshot({ path: path.join(shots, 'browser_blueprint.png') });
    if (!(blueprint.lit > 0.02)) fail(`canvas looks blank (${(100 * blueprint.lit).toFixed(2)} % lit)`);

    // Next step: the picture changes and the panel names the step's part.
    await page.click('#next');
    const first = await pixelStats();
    const firstPart = await page.textContent('#part-label');
    if (first.hash === blueprint.hash) fail('the next button did not change the picture');
    if (firstPart !== plan.steps[0].part) fail(`step 1 panel says ${firstPart}, plan ${plan.steps[0].part}`);

    // Slider to a middle step, mid-path.
    if (stepCount >= 2) {
      await page.evaluate(() => window.assembleViewer.show(2, 0.5));
      const mid = await pixelStats();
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

    // Play runs the animation forward.
    await page.evaluate(() => window.assembleViewer.show(0, 1));
    await page.click('#play');
    await page.waitForTimeout(1500);
    const playing = await page.evaluate(() => window.assembleViewer.state());
    if (!(playing.step >= 1)) fail('play did not advance');
    if ((await page.textContent('#play')) !== 'pause') fail('play button does not show pause');

    if (errors.length) fail('console errors:\n  ' + errors.join('\n  '));
    if (!process.exitCode) console.log(`PASS: ${stepCount} steps, ${(100 * blueprint.lit).toFixed(1)} % of the canvas lit`);
  } finally {
    await browser.close();
  }
})().catch((e) => { fail(String(e && e.stack || e)); });
