// The lab's API token (README, "Security"): kept in this browser's localStorage, asked for on a 401.
//
//   storedToken()       the stored token, "" if none
//   askToken(reason)    open the token dialog (one however many requests wait); resolves to the token, "" if cancelled
//   forgetToken()       remove it from this browser
//
// Every change dispatches "ilcrc:token" on document, so the top bar can show or hide its "forget" button.

const KEY = "ilcrc.apiToken";
let pending = null;

export function storedToken() {
  try { return localStorage.getItem(KEY) || ""; } catch { return ""; }
}

function store(token) {
  try {
    if (token) localStorage.setItem(KEY, token);
    else localStorage.removeItem(KEY);
  } catch { /* storage disabled: the token lives until the dialog is asked again */ }
  document.dispatchEvent(new CustomEvent("ilcrc:token", { detail: { stored: Boolean(token) } }));
}

export const forgetToken = () => store("");

export function askToken(reason) {
  if (pending) return pending;
  const dialog = document.getElementById("token-dialog");
  if (!dialog) return Promise.resolve("");
  const input = document.getElementById("token-input");
  const forget = document.getElementById("token-forget");
  document.getElementById("token-reason").textContent = reason || "";
  forget.hidden = !storedToken();
  forget.onclick = () => { forgetToken(); forget.hidden = true; input.focus(); };
  input.value = "";
  dialog.returnValue = "";
  pending = new Promise((resolve) => {
    dialog.addEventListener("close", () => {
      pending = null;
      const token = dialog.returnValue === "use" ? input.value.trim() : "";
      if (token) store(token);
      resolve(token);
    }, { once: true });
  });
  dialog.showModal();
  input.focus();
  return pending;
}
