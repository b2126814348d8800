// Injected first into a copy of the report's index.html by report_browser.rs: after `load`, the page
// checks itself and writes what it found as JSON into <pre id="qov-check">.
(function () {
  var errors = [];
  window.addEventListener('error', function (e) {
    var t = e.target;
    if (t && t !== window && t.getAttribute) {
      errors.push('failed to load ' + (t.getAttribute('src') || t.getAttribute('href')));
    } else {
      errors.push('uncaught: ' + e.message);
    }
  }, true);
  window.addEventListener('unhandledrejection', function (e) { errors.push('unhandled rejection: ' + e.reason); });
  var originalError = console.error;
  console.error = function () {
    errors.push('console.error: ' + Array.prototype.join.call(arguments, ' '));
    originalError.apply(console, arguments);
  };
  window.addEventListener('load', function () {
    var root = document.documentElement;
    var images = Array.prototype.map.call(document.images, function (img) {
      var box = img.getBoundingClientRect();
      return { src: img.getAttribute('src'), complete: img.complete, naturalWidth: img.naturalWidth,
               left: box.left, right: box.right };
    });
    var missing = [];
    var anchors = document.querySelectorAll('a[href^="#"]');
    Array.prototype.forEach.call(anchors, function (a) {
      var id = decodeURIComponent(a.getAttribute('href').slice(1));
      if (!document.getElementById(id)) { missing.push(id); }
    });
    var wide = [];
    if (root.scrollWidth > window.innerWidth) {
      Array.prototype.forEach.call(document.body.querySelectorAll('*'), function (el) {
        var box = el.getBoundingClientRect();
        if (box.right > window.innerWidth + 0.5 && wide.length < 8) {
          wide.push(el.tagName.toLowerCase() + '.' + el.className + ' right=' + box.right);
        }
      });
    }
    var result = { innerWidth: window.innerWidth, clientWidth: root.clientWidth, scrollWidth: root.scrollWidth,
                   bodyScrollWidth: document.body.scrollWidth, images: images, anchors: anchors.length,
                   missingAnchors: missing, errors: errors, wide: wide,
                   sections: document.querySelectorAll('section[id]').length,
                   contents: document.querySelectorAll('nav a[href^="#"]').length };
    var pre = document.createElement('pre');
    pre.id = 'qov-check';
    pre.style.cssText = 'white-space: pre-wrap; word-break: break-all; max-width: 100%;';
    pre.textContent = JSON.stringify(result);
    document.body.appendChild(pre);
  });
})();
