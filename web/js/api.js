// The REST API (contract C5) under /api/v1. Every call throws an ApiError on a non-2xx answer,
// carrying the server's {"error": {"code", "field", "message"}} when it sent one.

export const API = '/api/v1';

export class ApiError extends Error {
  constructor(status, body, fallback) {
    const error = body && body.error ? body.error : {};
    super(error.message || fallback || `HTTP ${status}`);
    this.status = status;
    this.code = error.code || null;
    this.field = error.field || null;
    this.details = error;
  }
}

// The bearer token, when the service wants one (quell serve --tokens): asked for on the first
// 401 and kept for this tab's session only (sessionStorage), never in localStorage or a cookie.
const TOKEN_KEY = 'quell.token';

export function token() {
  try { return sessionStorage.getItem(TOKEN_KEY) || ''; } catch { return ''; }
}

export function signOut() {
  try { sessionStorage.removeItem(TOKEN_KEY); } catch { /* storage disabled */ }
  window.dispatchEvent(new Event('quell-token'));
}

// One dialog for every request refused at the same time; resolves with the token typed, or
// null when the user closes it.
let asking = null;
function askForToken(message) {
  if (asking) return asking;
  asking = new Promise((resolve) => {
    const dialog = document.createElement('dialog');
    dialog.id = 'token-dialog';
    dialog.innerHTML = '<form method="dialog"><h2>Sign in</h2><p class="token-message"></p>'
      + '<label>Access token <input id="token-input" type="password" autocomplete="off" required></label>'
      + '<div class="toolbar"><button id="token-submit" value="ok">Sign in</button>'
      + '<button id="token-cancel" value="cancel" formnovalidate>Cancel</button></div></form>';
    dialog.querySelector('.token-message').textContent = message;
    dialog.addEventListener('close', () => {
      const typed = dialog.returnValue === 'ok' ? dialog.querySelector('#token-input').value.trim() : '';
      dialog.remove();
      asking = null;
      if (typed) {
        try { sessionStorage.setItem(TOKEN_KEY, typed); } catch { /* kept for this call only */ }
        window.dispatchEvent(new Event('quell-token'));
      }
      resolve(typed || null);
    });
    document.body.append(dialog);
    dialog.showModal();
  });
  return asking;
}

// fetch with the token; on 401 asks for one (again, when the one given is not known) and retries.
export async function authFetch(url, init = {}) {
  for (;;) {
    const headers = { ...(init.headers || {}) };
    const current = token();
    if (current) headers.Authorization = `Bearer ${current}`;
    const response = await fetch(url, { ...init, headers });
    if (response.status !== 401) return response;
    const body = await response.clone().json().catch(() => null);
    const reason = current ? 'The token was not accepted' : 'This Quell service needs an access token';
    const detail = body && body.error && body.error.message ? ` (${body.error.message})` : '';
    if (!(await askForToken(`${reason}${detail}.`))) return response;
  }
}

async function request(method, path, { body, accept = 'application/json', contentType = 'application/json', signal } = {}) {
  const headers = { Accept: accept };
  if (body !== undefined) headers['Content-Type'] = contentType;
  let response;
  try {
    response = await authFetch(API + path, {
      method,
      headers,
      body: body === undefined ? undefined : typeof body === 'string' ? body : JSON.stringify(body),
      signal,
    });
  } catch (e) {
    if (e.name === 'AbortError') throw e;
    throw new ApiError(0, null, `Cannot reach the Quell service (${e.message})`);
  }
  const type = response.headers.get('Content-Type') || '';
  const isJson = type.includes('json');
  const payload = isJson ? await response.json().catch(() => null) : await response.text();
  if (!response.ok) {
    const fallback = `${method} ${path}: HTTP ${response.status}` + (typeof payload === 'string' && payload ? ` — ${payload.slice(0, 200)}` : '');
    throw new ApiError(response.status, isJson ? payload : null, fallback);
  }
  return payload;
}

export const api = {
  get: (path, options) => request('GET', path, options),
  post: (path, body, options) => request('POST', path, { ...options, body }),
  // A text body of another type, e.g. an FRF as text/csv for POST /plants.
  postText: (path, text, contentType, options) => request('POST', path, { ...options, body: String(text), contentType }),
  del: (path, options) => request('DELETE', path, options),
};

// A list answer may be a bare array or wrapped ({"jobs": [...]} / {"plants": [...]} / {"items": [...]}).
export function listOf(payload, key) {
  if (Array.isArray(payload)) return payload;
  if (payload && Array.isArray(payload[key])) return payload[key];
  if (payload && Array.isArray(payload.items)) return payload.items;
  return [];
}

// Names of the stored plants by id (GET /plants), to show "seed-stage-x@2" rather than an id;
// an empty map when the list cannot be read.
export async function plantNames() {
  try {
    return new Map(listOf(await api.get('/plants'), 'plants').filter((p) => p.name).map((p) => [p.id, p.name]));
  } catch {
    return new Map();
  }
}
