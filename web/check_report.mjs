// Opens a tagnav HTML report in headless Chromium (Debian's /usr/bin/chromium, driven by
// playwright-core) and checks what a person would see: no console or page errors, every
// figure rendered as an SVG with its expected series, the summary table listing each method.
// Usage: node check_report.mjs REPORT.html SCREENSHOT.png METHOD [METHOD ...]
// Exit 0 when all checks pass; prints one line per failed check otherwise.
import { chromium } from 'playwright-core';
import { pathToFileURL } from 'node:url';

const [report, screenshot, ...methods] = process.argv.slice(2);
if (!report || !screenshot) {
  console.error('usage: node check_report.mjs REPORT.html SCREENSHOT.png METHOD...');
  process.exit(2);
}

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--no-first-run', '--disable-quic',
         '--disable-background-networking', '--disable-component-update', '--disable-sync'],
});
const failures = [];
try {
  const page = await browser.newPage({ viewport: { width: 1300, height: 900 } });
  page.on('console', (msg) => { if (msg.type() === 'error') failures.push(`console error: ${msg.text()}`); });
  page.on('pageerror', (err) => failures.push(`page error: ${err.message}`));
  page.on('request', (req) => {
    if (!req.url().startsWith('file:') && !req.url().startsWith('data:')) failures.push(`network request: ${req.url()}`);
  });
  await page.goto(pathToFileURL(report).href, { waitUntil: 'load' });
  await page.waitForTimeout(500);

  const figures = ['map', 'error', 'cdf', 'lane', 'signals'];
  for (const id of figures) {
    const info = await page.evaluate((figId) => {
      const el = document.getElementById('fig-' + figId);
      if (!el) return null;
      return { svg: el.querySelectorAll('svg.main-svg').length,
               traces: (el.data || []).map((t) => t.name) };
    }, id);
    if (!info) { failures.push(`figure ${id}: element missing`); continue; }
    if (info.svg === 0) failures.push(`figure ${id}: no SVG rendered`);
    if (id !== 'signals') {
      for (const m of methods) {
        if (id === 'map' || id === 'lane' || id === 'error' || id === 'cdf') {
          if (!info.traces.includes(m)) failures.push(`figure ${id}: no series for method ${m}`);
        }
      }
    }
  }
  const mapTraces = await page.evaluate(() => document.getElementById('fig-map').data.map((t) => t.name));
  for (const expected of ['tags', 'ground truth']) {
    if (!mapTraces.includes(expected)) failures.push(`map: no '${expected}' series`);
  }
  const rows = await page.evaluate(() =>
    [...document.querySelectorAll('#summary tr td:first-child')].map((td) => td.textContent));
  for (const m of methods) if (!rows.includes(m)) failures.push(`summary table: no row for ${m}`);
  await page.screenshot({ path: screenshot, fullPage: true });
} finally {
  await browser.close();
}
if (failures.length) {
  for (const f of failures) console.log('FAIL ' + f);
  process.exit(1);
}
console.log(`report OK: ${report} (${methods.length} methods), screenshot ${screenshot}`);
