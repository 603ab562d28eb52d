// rollgen report pages: typeset every formula with KaTeX, make tables sortable.
// The page's <body> records what was done, for the browser tests:
// data-formulas (how many the page has), data-typeset (how many KaTeX drew) and
// data-formula-errors (how many it could not parse).
(function () {
  "use strict";

  function typeset() {
    var nodes = document.querySelectorAll(".math");
    var drawn = 0, errors = 0;
    for (var i = 0; i < nodes.length; i++) {
      var el = nodes[i];
      var tex = el.textContent;
      var display = el.classList.contains("display");
      try {
        // Display formulas are set in inline mode with \displaystyle: KaTeX breaks those
        // after + and = to fit the width, and never breaks a display-mode formula.
        katex.render(display ? "\\displaystyle " + tex : tex, el, {
          displayMode: false, throwOnError: true, strict: "ignore", maxExpand: 10000
        });
        drawn++;
      } catch (e) {
        errors++;
        el.classList.add("math-error");
        el.setAttribute("title", String(e.message || e));
        if (window.console) console.warn("KaTeX: " + e.message);
      }
    }
    document.body.setAttribute("data-typeset", String(drawn));
    document.body.setAttribute("data-formula-errors", String(errors));
  }

  function cellValue(row, k) {
    var c = row.children[k];
    var t = c ? c.textContent.trim() : "";
    var n = parseFloat(t.replace(/[\u2212]/g, "-"));
    return { text: t, num: isNaN(n) || !/^[-\u2212+]?[0-9.]/.test(t) ? null : n };
  }

  function sortBy(table, k, th) {
    var body = table.tBodies[0];
    if (!body) return;
    var dir = th.getAttribute("aria-sort") === "ascending" ? -1 : 1;
    var rows = Array.prototype.slice.call(body.rows);
    rows.sort(function (a, b) {
      var x = cellValue(a, k), y = cellValue(b, k);
      if (x.num !== null && y.num !== null) return dir * (x.num - y.num);
      return dir * x.text.localeCompare(y.text);
    });
    var ths = table.tHead.rows[0].cells;
    for (var i = 0; i < ths.length; i++) ths[i].removeAttribute("aria-sort");
    th.setAttribute("aria-sort", dir === 1 ? "ascending" : "descending");
    for (var j = 0; j < rows.length; j++) body.appendChild(rows[j]);
  }

  function sortable() {
    var tables = document.querySelectorAll("table.sortable");
    for (var i = 0; i < tables.length; i++) {
      (function (table) {
        if (!table.tHead) return;
        var ths = table.tHead.rows[0].cells;
        for (var k = 0; k < ths.length; k++) {
          (function (k, th) {
            th.setAttribute("title", "sort by this column");
            th.addEventListener("click", function () { sortBy(table, k, th); });
          })(k, ths[k]);
        }
      })(tables[i]);
    }
  }

  function start() {
    if (typeof katex === "undefined") {
      document.body.setAttribute("data-formula-errors", "katex missing");
    } else {
      typeset();
    }
    sortable();
    document.body.setAttribute("data-ready", "1");
  }

  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", start);
  else start();
})();
