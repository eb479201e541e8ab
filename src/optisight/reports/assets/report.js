// Sorting of the per-episode table and opening of an episode's details (no network, no deps).
(function () {
  "use strict";
  function cellValue(row, index, type) {
    var cell = row.cells[index];
    var raw = cell.getAttribute("data-value");
    var text = raw !== null ? raw : cell.textContent.trim();
    if (type === "num") {
      var x = parseFloat(text);
      return isNaN(x) ? -Infinity : x;
    }
    return text.toLowerCase();
  }
  function sortBy(table, th) {
    var headers = Array.prototype.slice.call(table.tHead.rows[0].cells);
    var index = headers.indexOf(th);
    var type = th.getAttribute("data-type") || "text";
    var ascending = !th.classList.contains("asc");
    headers.forEach(function (h) { h.classList.remove("asc", "desc"); });
    th.classList.add(ascending ? "asc" : "desc");
    var body = table.tBodies[0];
    var rows = Array.prototype.slice.call(body.rows);
    rows.sort(function (a, b) {
      var x = cellValue(a, index, type), y = cellValue(b, index, type);
      var c = x < y ? -1 : x > y ? 1 : 0;
      return ascending ? c : -c;
    });
    rows.forEach(function (r) { body.appendChild(r); });
  }
  function openEpisode(id) {
    var details = document.getElementById(id);
    if (!details) { return; }
    details.open = true;
    details.scrollIntoView({ block: "start" });
  }
  document.addEventListener("DOMContentLoaded", function () {
    document.querySelectorAll("table.sortable").forEach(function (table) {
      Array.prototype.forEach.call(table.tHead.rows[0].cells, function (th) {
        th.addEventListener("click", function () { sortBy(table, th); });
      });
    });
    document.querySelectorAll("button.open").forEach(function (b) {
      b.addEventListener("click", function () { openEpisode(b.getAttribute("data-target")); });
    });
    if (location.hash.length > 1) { openEpisode(location.hash.slice(1)); }
  });
})();
