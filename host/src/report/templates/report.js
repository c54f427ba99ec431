"use strict";
// The report's behaviour: the task table's filter and sort, and the journal viewer, which
// inflates the embedded journal renderings (gzip, base64) once, on first use.
(function () {
  const table = document.getElementById("task-table");
  const rows = Array.from(table.tBodies[0].rows);
  const filter = document.getElementById("filter");
  const failedOnly = document.getElementById("failed-only");
  const shown = document.getElementById("shown");

  function applyFilter() {
    const words = filter.value.toLowerCase().split(/\s+/).filter(Boolean);
    let count = 0;
    for (const row of rows) {
      const text = row.textContent.toLowerCase();
      const visible = words.every((w) => text.includes(w)) &&
        (!failedOnly.checked || row.dataset.failed === "1");
      row.hidden = !visible;
      if (visible) count += 1;
    }
    shown.textContent = count + " of " + rows.length + " tasks";
  }
  filter.addEventListener("input", applyFilter);
  failedOnly.addEventListener("change", applyFilter);

  function sortKey(row, column, numeric) {
    const cell = row.cells[column];
    const value = cell.dataset.sort !== undefined ? cell.dataset.sort : cell.textContent.trim();
    return numeric ? parseFloat(value) : value;
  }
  Array.from(table.tHead.rows[0].cells).forEach((header, column) => {
    header.addEventListener("click", () => {
      const numeric = header.dataset.type === "number";
      const ascending = header.getAttribute("aria-sort") !== "ascending";
      for (const other of table.tHead.rows[0].cells) other.removeAttribute("aria-sort");
      header.setAttribute("aria-sort", ascending ? "ascending" : "descending");
      const sign = ascending ? 1 : -1;
      const sorted = rows.slice().sort((a, b) => {
        const x = sortKey(a, column, numeric), y = sortKey(b, column, numeric);
        if (numeric) return sign * (x - y);
        return sign * String(x).localeCompare(String(y), undefined, { numeric: true });
      });
      for (const row of sorted) table.tBodies[0].appendChild(row);
    });
  });

  let journals = null;
  function loadJournals() {
    if (journals === null) {
      const text = document.getElementById("journals").textContent.trim();
      const bytes = Uint8Array.from(atob(text), (c) => c.charCodeAt(0));
      const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
      journals = new Response(stream).text().then(JSON.parse);
    }
    return journals;
  }

  const dialog = document.getElementById("journal");
  const body = document.getElementById("journal-body");
  async function showJournal() {
    const prefix = "#journal:";
    if (!location.hash.startsWith(prefix)) return;
    const key = decodeURIComponent(location.hash.slice(prefix.length));
    const all = await loadJournals();
    body.innerHTML = key in all ? all[key] : "<p class=\"error\">no journal named " +
      key.replace(/[<>&"]/g, "") + " in this report</p>";
    if (!dialog.open) dialog.showModal();
    dialog.scrollTop = 0;
  }
  dialog.addEventListener("close", () => {
    if (location.hash.startsWith("#journal:")) history.replaceState(null, "", location.pathname);
  });
  window.addEventListener("hashchange", showJournal);
  // For scripts (and the browser test): resolves once the journals are readable.
  window.homieReport = { ready: loadJournals().then(() => showJournal()).then(() => true) };
})();
