// Opens a tagnav HTML report in headless Chromium (Debian's /usr/bin/chromium, driven by
// playwright-core) and checks what a person would see: no console or page errors, every
// figure rendered as an SVG with its expected series, the summary table listing each method.
// Every figure must show a title and axis titles with units ("[...]"), the map must keep
// 1 m east = 1 m north on screen, and with --bound the error figure must carry the PCRB.
// Usage: node check_report.mjs REPORT.html SCREENSHOT.png [--bound] METHOD [METHOD ...]
// Exit 0 when all checks pass; prints one line per failed check otherwise.
import { openReport } from './open_report.mjs';

const [report, screenshot, ...rest] = process.argv.slice(2);
const expectBound = rest.includes('--bound');
const methods = rest.filter((m) => m !== '--bound');
if (!report || !screenshot) {
  console.error('usage: node check_report.mjs REPORT.html SCREENSHOT.png METHOD...');
  process.exit(2);
}

const failures = [];
const { browser, page } = await openReport(report, failures);
try {
  const figures = ['map', 'error', 'cdf', 'lane', 'lanep', 'consistency', 'signals'];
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
  for (const id of figures) {
    const labels = await page.evaluate((figId) => {
      const el = document.getElementById('fig-' + figId);
      const text = (sel) => [...el.querySelectorAll(sel)].map((n) => n.textContent.trim()).join(' ');
      return { title: text('.gtitle'), x: text('.xtitle'), y: text('.ytitle') };
    }, id);
    if (!labels.title) failures.push(`figure ${id}: no title drawn`);
    for (const axis of ['x', 'y']) {
      if (!labels[axis]) failures.push(`figure ${id}: no ${axis} axis title drawn`);
      else if (!/\[.+\]/.test(labels[axis])) failures.push(`figure ${id}: ${axis} axis title '${labels[axis]}' has no [unit]`);
    }
  }
  const scale = await page.evaluate(() => {
    const l = document.getElementById('fig-map')._fullLayout;
    const perUnit = (a) => a._length / Math.abs(a.range[1] - a.range[0]);
    return { x: perUnit(l.xaxis), y: perUnit(l.yaxis) };
  });
  if (!(Math.abs(scale.x / scale.y - 1) < 0.01)) {
    failures.push(`map: unequal scale (${scale.x.toFixed(3)} px/m east, ${scale.y.toFixed(3)} px/m north)`);
  }
  if (expectBound) {
    const errorTraces = await page.evaluate(() => document.getElementById('fig-error').data.map((t) => t.name));
    for (const kind of ['PCRB filtering', 'PCRB smoothing']) {
      if (!errorTraces.some((n) => n.startsWith(kind))) failures.push(`figure error: no '${kind}' series`);
    }
    const header = await page.evaluate(() => [...document.querySelectorAll('#summary th')].map((th) => th.textContent));
    if (!header.includes('RMS / bound')) failures.push('summary table: no RMS / bound column');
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
