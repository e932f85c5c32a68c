import { ProtocolError } from "./errors";

/** Field readers for server JSON: a wrong type is a ProtocolError, never a silent NaN. */
export type JsonObject = Record<string, unknown>;

export function asObject(value: unknown, what: string): JsonObject {
  if (typeof value !== "object" || value === null || Array.isArray(value)) {
    throw new ProtocolError("bad_message", `${what} is not a JSON object`);
  }
  return value as JsonObject;
}

export function parseJsonObject(text: string, what: string): JsonObject {
  let value: unknown;
  try {
    value = JSON.parse(text);
  } catch {
    throw new ProtocolError("bad_json", `${what} is not valid JSON`);
  }
  return asObject(value, what);
}

function wrong(what: string, key: string, type: string): ProtocolError {
  return new ProtocolError("bad_message", `${what}: "${key}" is not ${type}`);
}

export function optNumber(o: JsonObject, key: string, what: string): number | null {
  const v = o[key];
  if (v === undefined || v === null) return null;
  if (typeof v !== "number" || !Number.isFinite(v)) throw wrong(what, key, "a number");
  return v;
}

export function reqNumber(o: JsonObject, key: string, what: string): number {
  const v = optNumber(o, key, what);
  if (v === null) throw new ProtocolError("bad_message", `${what}: "${key}" is missing`);
  return v;
}

export function optString(o: JsonObject, key: string, what: string): string | null {
  const v = o[key];
  if (v === undefined || v === null) return null;
  if (typeof v !== "string") throw wrong(what, key, "a string");
  return v;
}

export function reqString(o: JsonObject, key: string, what: string): string {
  const v = optString(o, key, what);
  if (v === null) throw new ProtocolError("bad_message", `${what}: "${key}" is missing`);
  return v;
}

export function optBool(o: JsonObject, key: string, what: string): boolean | null {
  const v = o[key];
  if (v === undefined || v === null) return null;
  if (typeof v !== "boolean") throw wrong(what, key, "a boolean");
  return v;
}

export function optArray(o: JsonObject, key: string, what: string): unknown[] | null {
  const v = o[key];
  if (v === undefined || v === null) return null;
  if (!Array.isArray(v)) throw wrong(what, key, "an array");
  return v;
}
