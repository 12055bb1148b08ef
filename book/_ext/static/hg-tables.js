// Tables never hide columns: a table that is still wider than its column after its cells wrap is
// shown as cards, one per row, each cell labelled with its column's heading (a transpose a reader can
// scroll down, not sideways). Re-checked when the window is resized. No network, no library.
(function () {
  function host(t) {
    for (var e = t.parentElement; e; e = e.parentElement) {
      var o = getComputedStyle(e).overflowX;
      if (o === 'auto' || o === 'scroll' || e.tagName === 'MAIN' || e.tagName === 'ARTICLE') return e;
    }
    return document.body;
  }
  function headings(t) {
    var rows = t.tHead ? t.tHead.rows : [];
    var last = rows.length ? rows[rows.length - 1] : null;
    if (!last) return [];
    var out = [];
    for (var c = 0; c < last.cells.length; c++) {
      var span = last.cells[c].colSpan || 1;
      for (var k = 0; k < span; k++) out.push(last.cells[c].textContent.trim());
    }
    return out;
  }
  function label(t) {
    var names = headings(t);
    var body = t.tBodies.length ? t.tBodies : [t];
    for (var b = 0; b < body.length; b++) {
      for (var r = 0; r < body[b].rows.length; r++) {
        var cells = body[b].rows[r].cells;
        var offset = names.length - cells.length;  // a row-heading column without a heading
        for (var c = 0; c < cells.length; c++) {
          var name = names[c + Math.max(offset, 0)] || '';
          if (name && !cells[c].hasAttribute('data-label')) cells[c].setAttribute('data-label', name);
        }
      }
    }
  }
  function fit() {
    document.querySelectorAll('.bd-article table').forEach(function (t) {
      t.classList.remove('hg-cards');
      var h = host(t);
      if (t.getBoundingClientRect().width > h.clientWidth + 2) {
        label(t);
        t.classList.add('hg-cards');
      }
    });
  }
  var timer = null;
  function later() { clearTimeout(timer); timer = setTimeout(fit, 150); }
  if (document.readyState === 'loading') document.addEventListener('DOMContentLoaded', fit); else fit();
  window.addEventListener('load', function () {
    fit();
    // typeset mathematics changes the width of cells: fit again once MathJax is done
    if (window.MathJax && MathJax.startup && MathJax.startup.promise) MathJax.startup.promise.then(fit);
  });
  window.addEventListener('resize', later);
})();
