// Opens a tagnav HTML report in headless Chromium (Debian's /usr/bin/chromium, driven by
// playwright-core) and checks what a person would see: no console or page errors, every
// figure rendered as an SVG with its expected series, the summary table listing each method.
// Usage: node check_report.mjs REPORT.html SCREENSHOT.png METHOD [METHOD ...]
// Exit 0 when all checks pass; prints one line per failed check otherwise.
import { openReport } from './open_report.mjs';

const [report, screenshot, ...methods] = process.argv.slice(2);
if (!report || !screenshot) {
  console.error('usage: node check_report.mjs REPORT.html SCREENSHOT.png METHOD...');
  process.exit(2);
}

const failures = [];
const { browser, page } = await openReport(report, failures);
try {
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
