// Figures enlarge on click: a figure shrunk to the page (e.g. 353 px on a phone) opens at its own
// size in an overlay that scrolls; a second click, or Escape, closes it. No network, no library.
(function () {
  function close(ov) { if (ov && ov.parentNode) ov.parentNode.removeChild(ov); document.body.classList.remove('hg-zoomed'); }
  function open(img) {
    var ov = document.createElement('div');
    ov.className = 'hg-zoom-overlay';
    ov.setAttribute('role', 'dialog');
    ov.setAttribute('aria-label', 'enlarged figure (click or Escape to close)');
    var big = document.createElement('img');
    big.src = img.currentSrc || img.src;
    big.alt = img.alt || '';
    ov.appendChild(big);
    ov.addEventListener('click', function () { close(ov); });
    document.body.appendChild(ov);
    document.body.classList.add('hg-zoomed');
  }
  function setup() {
    var imgs = document.querySelectorAll('.bd-article .cell_output img, .bd-article img.hg-figure, .hg-verdict img');
    imgs.forEach(function (img) {
      if (img.closest('a')) return;
      img.classList.add('hg-zoomable');
      img.setAttribute('tabindex', '0');
      img.setAttribute('title', 'click to enlarge');
      img.addEventListener('click', function () { open(img); });
      img.addEventListener('keydown', function (e) { if (e.key === 'Enter') open(img); });
    });
    document.addEventListener('keydown', function (e) {
      if (e.key === 'Escape') close(document.querySelector('.hg-zoom-overlay'));
    });
  }
  if (document.readyState === 'loading') document.addEventListener('DOMContentLoaded', setup); else setup();
})();
