// The loader of animation.html: creates window.ffsmViewer with its `ready` promise, turns the embedded module texts (three.js, OrbitControls, the viewer) into blob URLs with their imports rewritten, and imports the viewer; a failure is shown on the page and logged.
(function () {
  'use strict';
  var resolveReady, rejectReady;
  var ready = new Promise(function (resolve, reject) {
    resolveReady = resolve;
    rejectReady = reject;
  });
  window.ffsmViewer = { ready: ready };
  // Private to the viewer module: it fills the hook and settles `ready`.
  window.__ffsmViewerStart = { resolve: resolveReady, reject: rejectReady };
  function fail(e) {
    console.error('ffsm viewer: cannot start:', e);
    var box = document.getElementById('error');
    if (box) {
      box.hidden = false;
      box.textContent = 'The viewer could not start: ' + (e && e.message ? e.message : String(e));
    }
    rejectReady(e);
  }
  try {
    var text = function (id) { return document.getElementById(id).textContent; };
    var url = function (src) {
      return URL.createObjectURL(new Blob([src], { type: 'text/javascript' }));
    };
    var three = url(text('three-src'));
    var bare = /from\s*(['"])three\1/g;
    var orbit = url(text('orbit-src').replace(bare, "from '" + three + "'"));
    var viewer = url(text('viewer-src')
      .replace(bare, "from '" + three + "'")
      .replace(/from\s*(['"])three\/addons\/controls\/OrbitControls\.js\1/g, "from '" + orbit + "'"));
    import(viewer).catch(fail);
  } catch (e) {
    fail(e);
  }
})();
