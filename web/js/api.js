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

async function request(method, path, { body, accept = 'application/json', contentType = 'application/json', signal } = {}) {
  const headers = { Accept: accept };
  if (body !== undefined) headers['Content-Type'] = contentType;
  let response;
  try {
    response = await fetch(API + path, {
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
