import { ProtocolError } from "../protocol/errors";

/** An HTTP failure of the JSON API, with a message fit for the page. */
export class ApiError extends Error {
  constructor(readonly status: number, message: string) {
    super(message);
    this.name = "ApiError";
  }
}

/** GET of a JSON API path with the page's token (Authorization header, PROTOCOL.md). */
export async function getJson(path: string, token: string | null): Promise<unknown> {
  const headers: Record<string, string> = {};
  if (token) headers["Authorization"] = `Bearer ${token}`;
  let response: Response;
  try {
    response = await fetch(path, { headers, cache: "no-store" });
  } catch (e) {
    throw new ApiError(0, `cannot reach the server (${e instanceof Error ? e.message : String(e)})`);
  }
  const text = await response.text();
  if (response.status === 401) {
    throw new ApiError(401, token ? "unauthorized: the token in the page URL was refused" : "unauthorized: open the page with ?token=TOKEN");
  }
  if (!response.ok) {
    let detail = text;
    try {
      const body = JSON.parse(text) as { error?: unknown };
      if (typeof body.error === "string") detail = body.error;
    } catch {
      /* not JSON: show the text as it is */
    }
    throw new ApiError(response.status, `${path}: HTTP ${response.status} ${detail}`.trim());
  }
  try {
    return JSON.parse(text) as unknown;
  } catch {
    throw new ProtocolError("bad_json", `${path} did not answer JSON`);
  }
}
