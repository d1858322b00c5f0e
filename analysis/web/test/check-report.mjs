// Loads an interactive report in headless Chromium (Debian's, driven by playwright-core) and
// prints what rendered as one JSON line; analysis/tests/test_interactive.py judges it.
//
//   node test/check-report.mjs REPORT.html [SCREENSHOT.png]
//
// Environment: CHROMIUM (default /usr/bin/chromium).
import { chromium } from 'playwright-core';
import { pathToFileURL } from 'node:url';

const [file, screenshot] = process.argv.slice(2);
if (!file) {
  console.error('usage: node test/check-report.mjs REPORT.html [SCREENSHOT.png]');
  process.exit(2);
}

// No sandbox as root; no background networking (the page must need no network, and Chromium's
// own connections would only add noise); WebGL through SwiftShader, as there is no GPU.
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: ['--no-sandbox', '--disable-quic', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--use-angle=swiftshader',
    '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
});
const result = { console_errors: [], page_errors: [], requests: [], seconds: {} };
const t0 = Date.now();
const lap = (name) => { result.seconds[name] = (Date.now() - t0) / 1000; };
lap('launched');
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 900 } });
  page.on('console', (m) => { if (m.type() === 'error') result.console_errors.push(m.text()); });
  page.on('pageerror', (e) => result.page_errors.push(String(e)));
  page.on('request', (r) => result.requests.push(r.url()));
  // Generous bounds: a 5 MB page parses slowly on a loaded 2-core machine.
  await page.goto(pathToFileURL(file).href, { waitUntil: 'load', timeout: 240000 });
  lap('loaded');
  await page.waitForFunction(() => window.ilgmReport && window.ilgmReport.ready,
    null, { timeout: 240000 });
  lap('ready');
  Object.assign(result, await page.evaluate(() => {
    const r = window.ilgmReport;
    const plots = r.plots.map((id) => {
      const div = document.getElementById(id);
      const mean = div.data.filter((t) => t.meta && t.meta.kind === 'mean');
      return {
        id, traces: mean.length,
        configs: [...new Set(mean.map((t) => t.meta.config))].length,
        // plotly draws each visible trace's line as an SVG path in the scatter layer
        drawn_lines: div.querySelectorAll('.scatterlayer .trace .js-line').length,
      };
    });
    const refs = [...document.querySelectorAll('[src],[href]')]
      .map((el) => el.getAttribute('src') || el.getAttribute('href'));
    return {
      configs: r.configs, plots,
      viewer: r.viewer ? r.viewer.drawnPixels() : null,
      grasps: document.querySelectorAll('#grasp-select option').length,
      message: (document.querySelector('#grasp-view.message') || {}).textContent || '',
      remote_refs: refs.filter((u) => /^(https?:)?\/\//i.test(u)),
    };
  }));
  // Clicking a configuration in the first plot's legend hides its mean line and band.
  if (result.plots.length) {
    const id = result.plots[0].id;
    await page.locator(`#${id} .legend .traces .legendtoggle`).first().click();
    await page.waitForTimeout(500);
    result.legend_click = await page.evaluate((id) => {
      const div = document.getElementById(id);
      return {
        hidden: div.data.filter((t) => t.meta.kind === 'mean' && t.visible === 'legendonly')
          .map((t) => t.meta.config),
        drawn_lines: div.querySelectorAll('.scatterlayer .trace .js-line').length,
      };
    }, id);
  }
  // Turning the view must redraw it (the controls are wired to the renderer).
  if (result.viewer) {
    const canvas = page.locator('#grasp-view canvas');
    await canvas.scrollIntoViewIfNeeded();
    const box = await canvas.boundingBox();
    await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
    await page.mouse.down();
    await page.mouse.move(box.x + box.width / 2 + 150, box.y + box.height / 2 + 40,
      { steps: 5 });
    await page.mouse.up();
    result.viewer_after_drag = await page.evaluate(() => window.ilgmReport.viewer.drawnPixels());
  }
  lap('checked');
  if (screenshot) await page.screenshot({ path: screenshot, fullPage: true });
} finally {
  await browser.close();
}
console.log(JSON.stringify(result));
