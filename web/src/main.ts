import "./style.css";
import { parseRoute } from "./net/route";
import { showLive } from "./live";
import { installTestHook } from "./testHook";
import { showSessionList } from "./ui/sessionList";
import { el } from "./ui/dom";

const root = document.getElementById("app");
if (!root) throw new Error("index.html has no #app");
const route = parseRoute(window.location.search);
const hook = installTestHook();

const fail = (e: unknown) => {
  const message = e instanceof Error ? e.message : String(e);
  hook.error = message;
  root.append(el("div", "banner error", message));
};

if (route.view === "list") showSessionList(root, route.token).catch(fail);
else showLive(root, route, hook).catch(fail);
