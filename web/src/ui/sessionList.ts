import { getJson } from "../net/api";
import { pageLink } from "../net/route";
import { parseMapList, parseSessionList, type MapInfo, type SessionInfo } from "../protocol/api";
import { el } from "./dom";

function when(ns: number | null): string {
  return ns === null ? "" : new Date(ns / 1e6).toLocaleString();
}

function table(head: string[], rows: HTMLElement[][]): HTMLTableElement {
  const t = el("table");
  const tr = el("tr");
  for (const h of head) tr.append(el("th", "", h));
  t.append(tr);
  for (const r of rows) {
    const row = el("tr");
    for (const cell of r) {
      const td = el("td");
      td.append(cell);
      row.append(td);
    }
    t.append(row);
  }
  return t;
}

function link(text: string, href: string): HTMLAnchorElement {
  const a = el("a", "", text);
  a.href = href;
  return a;
}

const text = (s: string | number | null) => el("span", "", s === null ? "–" : String(s));

/** The `/?list` page: sessions (live first, as the server orders them) and stored maps. */
export async function showSessionList(root: HTMLElement, token: string | null): Promise<void> {
  const [sessions, maps]: [SessionInfo[], MapInfo[]] = await Promise.all([
    getJson("/api/v1/sessions", token).then(parseSessionList),
    getJson("/api/v1/maps", token).then(parseMapList),
  ]);
  const page = el("div", "list");
  page.append(el("h2", "", "Sessions"));
  if (sessions.length === 0) page.append(el("p", "", "No sessions yet."));
  else
    page.append(
      table(
        ["session", "name", "state", "frames", "Gaussians", "loops", "started", ""],
        sessions.map((s) => [
          link(s.id, pageLink({ session: s.id }, token)), text(s.name), text(s.live ? `live (${s.state ?? "?"})` : s.state ?? "finished"),
          text(s.frames), text(s.gaussians), text(s.loopClosures), text(when(s.createdNs)),
          s.mapId ? link("map", pageLink({ map: s.mapId }, token)) : text(""),
        ]),
      ),
    );
  page.append(el("h2", "", "Stored maps"));
  if (maps.length === 0) page.append(el("p", "", "No stored maps yet."));
  else
    page.append(
      table(
        ["map", "name", "keyframes", "Gaussians", "updated"],
        maps.map((m) => [link(m.id, pageLink({ map: m.id }, token)), text(m.name), text(m.keyframes), text(m.gaussians), text(when(m.updatedNs))]),
      ),
    );
  root.replaceChildren(page);
}
