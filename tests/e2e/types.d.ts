// What the end-to-end tests add to the page's window (www/types.d.ts has the page's own).
interface Window {
  /** axe-core, injected by the accessibility test. */
  axe: any;
  /** The MAS progress test's observer (page.exposeFunction). */
  klProgressSeen: (done: number, total: number) => void;
}
