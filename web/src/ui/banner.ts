import { el } from "./dom";

/** The on-page message line: errors (lost connection, 401, unknown session) and notices. */
export class Banner {
  readonly element = el("div", "banner hidden");

  error(text: string): void {
    this.show(text, "error");
  }

  notice(text: string): void {
    this.show(text, "notice");
  }

  clear(): void {
    this.element.className = "banner hidden";
    this.element.textContent = "";
  }

  text(): string {
    return this.element.classList.contains("hidden") ? "" : this.element.textContent ?? "";
  }

  private show(text: string, kind: string): void {
    this.element.className = `banner ${kind}`;
    this.element.textContent = text;
  }
}
