// Shared by the report checks: opens a report file in headless Chromium (Debian's
// /usr/bin/chromium or $CHROMIUM, driven by playwright-core) and records, into `failures`,
// every console error, page error and network request (a report must open offline).
import { chromium } from 'playwright-core';
import { pathToFileURL } from 'node:url';

export async function openReport(report, failures) {
  const browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--no-first-run', '--disable-quic',
           '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
  try {
    const page = await browser.newPage({ viewport: { width: 1300, height: 900 } });
    page.on('console', (msg) => { if (msg.type() === 'error') failures.push(`console error: ${msg.text()}`); });
    page.on('pageerror', (err) => failures.push(`page error: ${err.message}`));
    page.on('request', (req) => {
      if (!req.url().startsWith('file:') && !req.url().startsWith('data:')) failures.push(`network request: ${req.url()}`);
    });
    await page.goto(pathToFileURL(report).href, { waitUntil: 'load' });
    await page.waitForTimeout(500);
    return { browser, page };
  } catch (err) {
    await browser.close();
    throw err;
  }
}
