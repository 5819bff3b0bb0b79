/* SPDX-License-Identifier: MIT */
/* dashboard.mjs BASE TOKEN SPECS [SHOTS]: drives the dashboard at BASE/ in a real headless
 * Chromium (Debian's /usr/bin/chromium through puppeteer-core) against a real velumd that has
 * the bearer token TOKEN: the token form, a bad spec's problems with their JSON Pointers (the same
 * list as the API's 422), a spec uploaded from a file and submitted through the form, the job
 * watched to the end on its page (report, log tail, files, preview), the list updating without
 * reload (progress and ETA of a running job) and filtered by state, a running job canceled with
 * the button, a job named with markup shown as text, and the page's Content-Security-Policy (no
 * violation reported by the browser). With SHOTS, a screenshot of each view goes there.
 * Prints "ok ..." / "FAIL ..." lines; exit 1 on any failure. */
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import puppeteer from 'puppeteer-core';

const [BASE, TOKEN, SPECS, SHOTS] = process.argv.slice(2);
const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';
const EVIL = '<script>window.__xss = 1</script><img src=x onerror="window.__xss = 2">';
let fails = 0;

function check(what, cond, detail) {
  if (cond) console.log('ok   ' + what);
  else { fails++; console.log('FAIL ' + what + (detail ? ': ' + detail : '')); }
}

async function api(p, opts = {}) {
  const o = {...opts, headers: {...(opts.headers || {}), Authorization: 'Bearer ' + TOKEN}};
  const r = await fetch(BASE + p, o);
  return {status: r.status, body: await r.json()};
}

async function shot(page, name) {
  if (!SHOTS) return;
  await page.screenshot({path: path.join(SHOTS, 'dashboard-' + name + '.png'), fullPage: true});
}

const text = (page, sel) => page.$eval(sel, (e) => e.textContent);
const visible = (page, id) => page.$eval('#' + id, (e) => !e.hidden);

async function waitText(page, sel, want, ms) {
  await page.waitForFunction((s, w) => {
    const e = document.querySelector(s);
    return e !== null && e.textContent.trim() === w;
  }, {timeout: ms, polling: 100}, sel, want);
}

async function tokenForm(page, cspSeen) {
  const resp = await page.goto(BASE + '/', {waitUntil: 'load'});
  const csp = resp.headers()['content-security-policy'] || '';
  check('Content-Security-Policy on the page', /script-src 'self'/.test(csp) &&
        /default-src 'none'/.test(csp) && !/unsafe-(inline|eval)/.test(csp), csp);
  await page.waitForSelector('#login:not([hidden])', {timeout: 10000});
  check('with a token configured the page asks for one', await visible(page, 'login'));
  await shot(page, 'token');
  await page.type('#token', TOKEN);
  await page.click('#login-form button');
  await page.waitForSelector('#list:not([hidden])', {timeout: 10000});
  check('after the token: the job list', await visible(page, 'list'));
  check('no CSP violation while loading', cspSeen.length === 0, cspSeen.join('; '));
}

async function badSpec(page) {
  const bad = fs.readFileSync(path.join(SPECS, 'invalid.json'), 'utf8');
  const want = await api('/v1/validate', {method: 'POST', body: bad,
                                          headers: {'Content-Type': 'application/json'}});
  await page.goto(BASE + '/#/submit');
  await page.waitForSelector('#submit:not([hidden])');
  await page.$eval('#spec-text', (e, v) => { e.value = v; }, bad);
  await page.click('#spec-validate');
  await page.waitForSelector('#spec-problems li', {timeout: 10000});
  const shown = await page.$$eval('#spec-problems li code', (es) => es.map((e) => e.textContent));
  const expected = want.body.errors.map((e) => e.pointer);
  check('a bad spec: the API answers 422 with pointers', want.status === 422 && expected.length > 1);
  check('the form lists every problem with its JSON Pointer, as the API',
        JSON.stringify(shown) === JSON.stringify(expected), JSON.stringify(shown));
  check('... including /bogus_key and /material/shear_modulus',
        shown.includes('/bogus_key') && shown.includes('/material/shear_modulus'));
  await shot(page, 'submit-problems');
}

async function submitUpload(page, tmp) {
  const spec = JSON.parse(fs.readFileSync(path.join(SPECS, 'quick.json'), 'utf8'));
  spec.name = EVIL;
  const file = path.join(tmp, 'evil.json');
  fs.writeFileSync(file, JSON.stringify(spec, null, 1));
  const input = await page.$('#spec-file');
  await input.uploadFile(file);
  await page.waitForFunction(() => document.getElementById('spec-text').value.includes('quick') ||
                             document.getElementById('spec-text').value.includes('membrane'),
                             {timeout: 5000});
  await page.click('#spec-submit');
  await page.waitForFunction(() => /^#\/jobs\/[a-z2-7]{26}$/.test(location.hash), {timeout: 10000});
  const id = (await page.evaluate(() => location.hash)).slice(7);
  const job = await api('/v1/jobs/' + id);
  check('submitted through the form (upload): the job exists', job.status === 200 &&
        job.body.name === EVIL, JSON.stringify(job.body.name));
  return id;
}

async function watchFinish(page, id) {
  await waitText(page, '#job-state', 'succeeded', 60000);
  check('watched the job finish on its page', true);
  check('progress bar full', await page.$eval('#job-progress', (e) => e.value === 1));
  check('the name with markup is shown as text', await text(page, '#job-name') === EVIL);
  const injected = await page.evaluate(() => ({
    xss: window.__xss, scripts: document.querySelectorAll('main script, main img[src="x"]').length}));
  check('... and nothing in it ran or became an element', injected.xss === undefined &&
        injected.scripts === 0, JSON.stringify(injected));
  await page.waitForFunction(() => document.getElementById('job-report').textContent.includes('termination'),
                             {timeout: 10000});
  check('the report is shown', (await text(page, '#job-report')).includes('"termination"'));
  check('the log tail is shown', (await text(page, '#job-log')).length > 0);
  const files = await page.$$eval('#job-files a', (as) => as.map((a) => a.dataset.name));
  check('download links for the files', ['result.h5', 'report.json', 'preview.svg', 'spec.json']
        .every((n) => files.includes(n)), files.join(','));
  await page.click('#job-preview-open');
  await page.waitForFunction(() => {
    const i = document.getElementById('job-preview-img');
    return !document.getElementById('job-preview').hidden && i.complete && i.naturalWidth > 0;
  }, {timeout: 10000});
  const src = await page.$eval('#job-preview-img', (i) => i.src);
  check('the preview opens (fetched with the token, shown as an image)', src.startsWith('blob:'));
  await shot(page, 'job');
  const dl = await page.evaluate(async (jid) => {
    const r = await fetch('/v1/jobs/' + jid + '/files/spec.json',
                          {headers: {Authorization: 'Bearer ' + sessionStorage.getItem('velum.token')}});
    return r.status;
  }, id);
  check('the page sends the token as Bearer', dl === 200);
}

async function listAndCancel(page) {
  const slow = fs.readFileSync(path.join(SPECS, 'slow.json'), 'utf8');
  const s = await api('/v1/jobs', {method: 'POST', body: slow, headers: {'Content-Type': 'application/json'}});
  const id = s.body.id;
  await page.goto(BASE + '/#/');
  await page.waitForSelector('#list:not([hidden])');
  const row = `#jobs tr[data-id="${id}"]`;
  await page.waitForFunction((r) => {
    const e = document.querySelector(r + ' td.eta');
    return e !== null && e.textContent !== '';
  }, {timeout: 60000, polling: 200}, row);
  const f1 = await page.$eval(row + ' progress', (e) => e.value);
  await page.waitForFunction((r, f) => document.querySelector(r + ' progress').value > f,
                             {timeout: 30000, polling: 200}, row, f1);
  check('the list updates without reload: progress of the running job grows, ETA shown', true);
  check('the job with markup in its name is a text cell in the list',
        (await page.$$eval('#jobs td a', (as) => as.map((a) => a.textContent))).includes(EVIL));
  await shot(page, 'list');
  await page.click('#filter-succeeded');
  await page.waitForFunction(() => {
    const rows = [...document.querySelectorAll('#jobs tbody tr')];
    return rows.length > 0 && rows.every((r) => r.dataset.state === 'succeeded');
  }, {timeout: 10000});
  check('the state filter keeps only succeeded jobs', true);
  await page.click('#filter-succeeded');
  await page.goto(BASE + '/#/jobs/' + id);
  await waitText(page, '#job-state', 'running', 20000);
  await page.click('#job-cancel');
  await waitText(page, '#job-state', 'canceled', 30000);
  const after = await api('/v1/jobs/' + id);
  check('canceled with the button', after.body.state === 'canceled', after.body.state);
}

async function main() {
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'velum-chromium-'));
  const browser = await puppeteer.launch({
    executablePath: CHROMIUM, headless: true,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
           '--disable-background-networking', '--disable-component-update', '--disable-sync',
           '--user-data-dir=' + path.join(tmp, 'profile')],
  });
  try {
    const page = await browser.newPage();
    await page.setViewport({width: 1100, height: 800});
    const cspSeen = [];
    page.on('console', (m) => { if (/Content Security Policy/i.test(m.text())) cspSeen.push(m.text()); });
    page.on('pageerror', (e) => check('no script error on the page', false, e.message));
    page.on('dialog', async (d) => { check('no dialog opened', false, d.message()); await d.dismiss(); });
    await tokenForm(page, cspSeen);
    await badSpec(page);
    const id = await submitUpload(page, tmp);
    await watchFinish(page, id);
    await listAndCancel(page);
    check('no CSP violation in the whole session', cspSeen.length === 0, cspSeen.join('; '));
  } finally {
    await browser.close();
    fs.rmSync(tmp, {recursive: true, force: true});
  }
}

main().then(() => process.exit(fails ? 1 : 0), (e) => {
  console.log('FAIL ' + (e && e.stack ? e.stack : e));
  process.exit(1);
});
