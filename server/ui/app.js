/* SPDX-License-Identifier: MIT */
/* app.js: the dashboard served at / (no framework). It reads the /v1 API with fetch(), sends
 * the bearer token when the service asked for one, and inserts every value from the service as
 * text (createElement / textContent only: a job name is never parsed as HTML). Views, chosen by
 * the URL's fragment: #/ the job list, #/jobs/ID one job, #/submit the spec form. */
'use strict';

const STATES = ['queued', 'running', 'canceling', 'succeeded', 'failed', 'canceled'];
const POLL_MS = 1000;
const LOG_TAIL = 4000;
let timer = null;
let view = 0; /* bumped on every navigation: answers for an older view are dropped */

function $(id) { return document.getElementById(id); }

/* A new element with text children (strings become text nodes, never markup). */
function el(tag, attrs, ...kids) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k === 'class') e.className = v;
    else e.setAttribute(k, v);
  }
  for (const k of kids) e.append(k instanceof Node ? k : document.createTextNode(String(k)));
  return e;
}

function token() { return sessionStorage.getItem('velum.token') || ''; }

class Unauthorized extends Error {}

/* fetch() of a path of this service with the token; a 401 opens the token form. */
async function api(path, opts) {
  const o = Object.assign({}, opts || {});
  o.headers = Object.assign({}, o.headers || {});
  if (token()) o.headers.Authorization = 'Bearer ' + token();
  const r = await fetch(path, o);
  if (r.status === 401) {
    showLogin(token() ? 'The token was not accepted.' : '');
    throw new Unauthorized('unauthorized');
  }
  return r;
}

async function json(path, opts) {
  const r = await api(path, opts);
  const body = await r.json();
  if (!r.ok) throw new Error(body.detail || body.title || ('HTTP ' + r.status));
  return body;
}

function status(msg) { $('status').textContent = msg || ''; }

function show(id) {
  for (const s of ['login', 'list', 'job', 'submit']) $(s).hidden = s !== id;
}

function showLogin(msg) {
  stopPolling();
  show('login');
  status(msg);
  $('token').focus();
}

function stopPolling() {
  if (timer !== null) clearTimeout(timer);
  timer = null;
}

/* Runs step now and again POLL_MS after each run ends, while the view is current. */
function poll(step) {
  const mine = view;
  const run = async () => {
    if (mine !== view) return;
    try {
      const again = await step(mine);
      if (again !== false && mine === view) timer = setTimeout(run, POLL_MS);
    } catch (e) {
      if (!(e instanceof Unauthorized) && mine === view) {
        status(e.message);
        timer = setTimeout(run, POLL_MS);
      }
    }
  };
  run();
}

function fmtSeconds(s) {
  if (s === null || s === undefined) return '';
  if (s < 10) return s.toFixed(1) + ' s';
  s = Math.round(s);
  if (s < 60) return s + ' s';
  if (s < 3600) return Math.floor(s / 60) + ' min ' + (s % 60) + ' s';
  return Math.floor(s / 3600) + ' h ' + Math.floor((s % 3600) / 60) + ' min';
}

function fmtTime(t) { return t ? new Date(t).toLocaleString() : ''; }

function stateCell(state) { return el('span', {class: 'state state-' + state}, state); }

/* ---- the job list ---- */

function checkedStates() {
  return STATES.filter((s) => $('filter-' + s).checked);
}

function buildFilters() {
  const fs = $('filters');
  const saved = (sessionStorage.getItem('velum.filter') || '').split(',');
  for (const s of STATES) {
    const box = el('input', {type: 'checkbox', id: 'filter-' + s, value: s});
    box.checked = saved.includes(s);
    box.addEventListener('change', () => {
      sessionStorage.setItem('velum.filter', checkedStates().join(','));
      route();
    });
    fs.append(el('label', {}, box, ' ' + s));
  }
}

async function etaOf(job) {
  if (job.state !== 'running' && job.state !== 'canceling') return '';
  const full = await json('/v1/jobs/' + encodeURIComponent(job.id));
  return fmtSeconds(full.progress.eta_seconds);
}

async function listStep(mine) {
  const q = checkedStates();
  const page = await json('/v1/jobs?limit=100' + (q.length ? '&state=' + q.join(',') : ''));
  const etas = await Promise.all(page.jobs.map(etaOf));
  if (mine !== view) return false;
  const rows = page.jobs.map((j, i) => {
    const bar = el('progress', {max: '1', value: String(j.progress.fraction)});
    const link = el('a', {href: '#/jobs/' + j.id}, j.name || '(no name)');
    return el('tr', {'data-id': j.id, 'data-state': j.state},
      el('td', {}, link), el('td', {}, stateCell(j.state)),
      el('td', {}, bar, ' ' + Math.round(j.progress.fraction * 100) + ' %'),
      el('td', {class: 'eta'}, etas[i]), el('td', {}, fmtTime(j.created_at)),
      el('td', {class: 'id'}, j.id));
  });
  $('jobs').tBodies[0].replaceChildren(...rows);
  $('list-empty').hidden = rows.length > 0;
  status('');
  return true;
}

/* ---- one job ---- */

/* A link that fetches the file with the token and saves it under its own name. */
function downloadLink(id, f) {
  const a = el('a', {href: '#', 'data-name': f.name}, f.name);
  a.addEventListener('click', async (ev) => {
    ev.preventDefault();
    try {
      const r = await api('/v1/jobs/' + id + '/files/' + encodeURIComponent(f.name));
      if (!r.ok) throw new Error('HTTP ' + r.status);
      const url = URL.createObjectURL(await r.blob());
      const save = el('a', {href: url, download: f.name});
      document.body.append(save);
      save.click();
      save.remove();
      setTimeout(() => URL.revokeObjectURL(url), 60000);
    } catch (e) {
      if (!(e instanceof Unauthorized)) status(e.message);
    }
  });
  return el('li', {}, a, ' (' + f.size + ' bytes, ' + f.content_type + ')');
}

async function openPreview(id) {
  const r = await api('/v1/jobs/' + id + '/files/preview.svg');
  if (!r.ok) throw new Error('preview: HTTP ' + r.status);
  const img = $('job-preview-img');
  if (img.src.startsWith('blob:')) URL.revokeObjectURL(img.src);
  img.src = URL.createObjectURL(await r.blob());
  $('job-preview').hidden = false;
}

function field(dl, name, value) {
  if (value === null || value === undefined || value === '') return;
  dl.append(el('dt', {}, name), el('dd', {}, value));
}

function renderJob(j) {
  $('job-name').textContent = j.name || '(no name)';
  const dl = $('job-fields');
  dl.replaceChildren();
  field(dl, 'id', j.id);
  dl.append(el('dt', {}, 'state'), el('dd', {id: 'job-state'}, stateCell(j.state)));
  field(dl, 'attempt', j.attempt + ' of ' + j.max_attempts);
  field(dl, 'created', fmtTime(j.created_at));
  field(dl, 'started', fmtTime(j.started_at));
  field(dl, 'finished', fmtTime(j.finished_at));
  if (j.failure) field(dl, 'failure', j.failure.kind + ': ' + j.failure.detail);
  if (j.summary && j.summary.wall_seconds !== undefined)
    field(dl, 'wall time', fmtSeconds(j.summary.wall_seconds));
  if (j.summary && j.summary.steps !== undefined) field(dl, 'steps', j.summary.steps);
  $('job-progress').value = j.progress.fraction;
  $('job-eta').textContent = Math.round(j.progress.fraction * 100) + ' %' +
    (j.progress.eta_seconds !== null ? ', ' + fmtSeconds(j.progress.eta_seconds) + ' left' : '');
  $('job-message').textContent = j.progress.message;
  $('job-cancel').disabled = j.terminal || j.state === 'canceling';
}

async function jobStep(id, mine) {
  const j = await json('/v1/jobs/' + id);
  const files = (await json('/v1/jobs/' + id + '/files')).files;
  const names = files.map((f) => f.name);
  let report = null;
  if (names.includes('report.json'))
    report = await (await api('/v1/jobs/' + id + '/files/report.json')).json();
  const lr = await api('/v1/jobs/' + id + '/log', {headers: {Range: 'bytes=-' + LOG_TAIL}});
  const log = lr.ok ? await lr.text() : '';
  if (mine !== view) return false;
  renderJob(j);
  $('job-files').replaceChildren(...files.map((f) => downloadLink(id, f)));
  $('job-preview-open').disabled = !names.includes('preview.svg');
  $('job-report').textContent = report ? JSON.stringify(report, null, 2) : '(none yet)';
  $('job-log').textContent = log;
  status('');
  return !j.terminal;
}

async function cancelJob() {
  const id = $('job').dataset.id;
  try {
    const r = await api('/v1/jobs/' + id + '/cancel', {method: 'POST'});
    const body = await r.json();
    if (!r.ok) throw new Error(body.detail || body.title);
    renderJob(body);
    route();
  } catch (e) {
    if (!(e instanceof Unauthorized)) status(e.message);
  }
}

/* ---- the spec form ---- */

function showProblems(body) {
  const list = $('spec-problems');
  list.replaceChildren(...(body.errors || []).map((p) =>
    el('li', {}, el('code', {}, p.pointer === '' ? '(the document)' : p.pointer), ' ' + p.message)));
  $('spec-result').textContent = body.detail ? body.title + ': ' + body.detail : body.title;
}

async function sendSpec(path) {
  $('spec-problems').replaceChildren();
  $('spec-result').textContent = '';
  try {
    const r = await api(path, {method: 'POST', headers: {'Content-Type': 'application/json'},
                               body: $('spec-text').value});
    const body = await r.json();
    if (!r.ok) return showProblems(body);
    if (path === '/v1/jobs') location.hash = '#/jobs/' + body.id;
    else $('spec-result').textContent = 'The spec is valid.';
  } catch (e) {
    if (!(e instanceof Unauthorized)) $('spec-result').textContent = e.message;
  }
}

function loadFile() {
  const f = $('spec-file').files[0];
  if (!f) return;
  const rd = new FileReader();
  rd.addEventListener('load', () => { $('spec-text').value = rd.result; });
  rd.readAsText(f);
}

/* ---- navigation ---- */

async function serviceLine() {
  try {
    const s = await json('/v1/service-info');
    $('service').textContent = s.name + ' ' + s.version + ', ' + s.workers_busy + '/' +
      s.workers + ' workers busy';
  } catch (e) { /* the views say what went wrong */ }
}

function route() {
  view++;
  stopPolling();
  status('');
  const h = location.hash || '#/';
  const m = /^#\/jobs\/([a-z2-7]{26})$/.exec(h);
  if (m) {
    show('job');
    $('job').dataset.id = m[1];
    $('job-preview').hidden = true;
    $('job-preview-img').removeAttribute('src');
    poll((mine) => jobStep(m[1], mine));
  } else if (h === '#/submit') {
    show('submit');
  } else {
    show('list');
    poll(listStep);
  }
  serviceLine();
}

function start() {
  buildFilters();
  $('login-form').addEventListener('submit', (ev) => {
    ev.preventDefault();
    sessionStorage.setItem('velum.token', $('token').value);
    $('token').value = '';
    route();
  });
  $('job-cancel').addEventListener('click', cancelJob);
  $('job-preview-open').addEventListener('click', () => {
    openPreview($('job').dataset.id).catch((e) => {
      if (!(e instanceof Unauthorized)) status(e.message);
    });
  });
  $('spec-file').addEventListener('change', loadFile);
  $('spec-validate').addEventListener('click', () => sendSpec('/v1/validate'));
  $('submit-form').addEventListener('submit', (ev) => { ev.preventDefault(); sendSpec('/v1/jobs'); });
  window.addEventListener('hashchange', route);
  route();
}

document.addEventListener('DOMContentLoaded', start);
