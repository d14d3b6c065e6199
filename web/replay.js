// HELP studio, the researcher's replay loader: the same page for every session id, so without
// the researcher token it says nothing of which sessions exist. With the token (after #), it asks
// the API which study the session is and opens that study's page in replay mode.
"use strict";
(async () => {
  const token = location.hash.slice(1);
  const id = location.pathname.split("/").pop();
  const el = document.getElementById("message");
  if (!token) { el.textContent = "Open the replay from the researcher page (the link carries the researcher token)."; return; }
  const r = await fetch("api/r/sessions/" + encodeURIComponent(id) + "/view?at=0", { headers: { Authorization: "Bearer " + token } });
  const v = await r.json().catch(() => ({}));
  if (!r.ok) { el.textContent = v.error || "The replay was refused (" + r.status + ")."; el.className = "message error"; return; }
  location.replace("researcher/replay/" + encodeURIComponent(id) + "/" + v.study + "#" + token);
})();
