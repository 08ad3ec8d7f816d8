// Frame player: steps through the PNG frames listed in .framelist. Plain JavaScript, no network.
(function () {
  var list = document.querySelectorAll('.framelist li');
  var img = document.getElementById('frame');
  if (!list.length || !img) return;
  var frames = [], labels = [];
  for (var i = 0; i < list.length; i++) { frames.push(list[i].getAttribute('data-src')); labels.push(list[i].getAttribute('data-label')); }
  var scrub = document.getElementById('scrub'), label = document.getElementById('label');
  var play = document.getElementById('play'), speed = document.getElementById('speed');
  var index = 0, timer = null;
  function show(i) {
    index = (i + frames.length) % frames.length;
    img.src = frames[index];
    scrub.value = index;
    label.textContent = labels[index];
  }
  function stop() { if (timer) { clearInterval(timer); timer = null; } play.textContent = '\u25B6 Play'; }
  function start() { stop(); timer = setInterval(function () { show(index + 1); }, 1000 / Number(speed.value)); play.textContent = '\u275A\u275A Pause'; }
  play.addEventListener('click', function () { if (timer) stop(); else start(); });
  document.getElementById('prev').addEventListener('click', function () { stop(); show(index - 1); });
  document.getElementById('next').addEventListener('click', function () { stop(); show(index + 1); });
  scrub.addEventListener('input', function () { stop(); show(Number(scrub.value)); });
  speed.addEventListener('change', function () { if (timer) start(); });
  // Where an MP4 is shown, the player is its fallback: shown when the video cannot play (no
  // H.264 decoder) or on request.
  var video = document.getElementById('video'), player = document.getElementById('player');
  if (video && player) {
    var fallback = function () { video.hidden = true; player.hidden = false; };
    var sources = video.getElementsByTagName('source');
    if (sources.length) sources[sources.length - 1].addEventListener('error', fallback);
    video.addEventListener('error', fallback);
    if (video.canPlayType && !video.canPlayType('video/mp4')) fallback();
    var link = document.getElementById('show-player');
    if (link) link.addEventListener('click', function (e) { e.preventDefault(); player.hidden = false; player.scrollIntoView(); });
  }
  // Preload so that playback does not flicker.
  frames.forEach(function (f) { var p = new Image(); p.src = f; });
})();
