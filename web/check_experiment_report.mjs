// Opens the report.html of `tagnav reproduce` (report::write_experiment_outputs) in headless
// Chromium (Debian's /usr/bin/chromium, driven by playwright-core) and checks what a reader
// would see: no console or page errors and no network requests, exactly one plotly chart per
// expected figure, each rendered as SVG with the expected number of traces, and every expected
// table with its number of body rows.
// Usage: node check_experiment_report.mjs REPORT.html SCREENSHOT.png figure:ID:TRACES... table:ID:ROWS...
// Exit 0 when all checks pass; prints one line per failed check otherwise.
import { openReport } from './open_report.mjs';

const [report, screenshot, ...specs] = process.argv.slice(2);
if (!report || !screenshot || specs.length === 0) {
  console.error('usage: node check_experiment_report.mjs REPORT.html SCREENSHOT.png ' +
                'figure:ID:TRACES... table:ID:ROWS...');
  process.exit(2);
}
const figures = [], tables = [];
for (const spec of specs) {
  const [kind, id, count] = spec.split(':');
  const expected = Number(count);
  if (!id || !Number.isInteger(expected) || (kind !== 'figure' && kind !== 'table')) {
    console.error(`bad expectation '${spec}' (figure:ID:TRACES or table:ID:ROWS)`);
    process.exit(2);
  }
  (kind === 'figure' ? figures : tables).push({ id, expected });
}

const failures = [];
const { browser, page } = await openReport(report, failures);
try {
  const charts = await page.evaluate(() => document.querySelectorAll('.js-plotly-plot').length);
  if (charts !== figures.length) failures.push(`${charts} plotly charts on the page, expected ${figures.length}`);
  for (const { id, expected } of figures) {
    const info = await page.evaluate((figId) => {
      const el = document.getElementById('fig-' + figId);
      if (!el) return null;
      return { svg: el.querySelectorAll('svg.main-svg').length,
               traces: (el.data || []).length,
               drawn: el.querySelectorAll('.scatterlayer .trace').length };
    }, id);
    if (!info) { failures.push(`figure ${id}: element missing`); continue; }
    if (info.svg === 0) failures.push(`figure ${id}: no SVG rendered`);
    if (info.traces !== expected) failures.push(`figure ${id}: ${info.traces} traces, expected ${expected}`);
    if (info.drawn !== expected) failures.push(`figure ${id}: ${info.drawn} traces drawn, expected ${expected}`);
  }
  for (const { id, expected } of tables) {
    const rows = await page.evaluate((tableId) => {
      const el = document.getElementById('table-' + tableId);
      return el ? el.querySelectorAll('tbody tr').length : null;
    }, id);
    if (rows === null) failures.push(`table ${id}: missing`);
    else if (rows !== expected) failures.push(`table ${id}: ${rows} rows, expected ${expected}`);
  }
  await page.screenshot({ path: screenshot, fullPage: true });
} finally {
  await browser.close();
}
if (failures.length) {
  for (const f of failures) console.log('FAIL ' + f);
  process.exit(1);
}
console.log(`experiment report OK: ${report} (${figures.length} figures, ${tables.length} tables), ` +
            `screenshot ${screenshot}`);
