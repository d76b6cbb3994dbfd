# browser_check DIR PAGE: opens DIR/PAGE in headless Chromium (Debian's chromium) over a loopback
# HTTP server and prints "images OK/TOTAL" (images that loaded with a size / all images) and any
# console message the page logged. Returns 77 when chromium is missing. Source it.
browser_check() {
  local dir=$1 page=$2
  command -v chromium >/dev/null || { echo "chromium not installed" >&2; return 77; }
  cat > "$dir/gx_check.html" <<HTML
<!DOCTYPE html><html><body><div id="r">pending</div><script>
const f = document.createElement('iframe'); f.src = '$page'; f.width = 1400; f.height = 900;
f.onload = () => {
  const imgs = [...f.contentDocument.images];
  const wait = () => {
    if (!imgs.every(i => i.complete)) return setTimeout(wait, 50);
    const ok = imgs.filter(i => i.naturalWidth > 0).length;
    document.getElementById('r').textContent = 'images ' + ok + '/' + imgs.length;
  };
  wait();
};
document.body.appendChild(f);
</script></body></html>
HTML
  local port
  port=$(/usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
  (cd "$dir" && exec /usr/bin/python3 -m http.server "$port" --bind 127.0.0.1 > /dev/null 2>&1) &
  local server=$!
  local up=0
  for _ in $(seq 100); do
    /usr/bin/python3 -c "import socket; socket.create_connection(('127.0.0.1', $port))" 2>/dev/null && { up=1; break; }
    sleep 0.1
  done
  [ $up = 1 ] || { kill "$server" 2>/dev/null; echo "images none (the HTTP server did not start)"; return 1; }
  chromium --headless --no-sandbox --disable-gpu --user-data-dir="$dir/.chromium" --enable-logging=stderr --v=0 \
      --virtual-time-budget=15000 --dump-dom "http://127.0.0.1:$port/gx_check.html" > "$dir/.dom.txt" 2> "$dir/.chromium.log"
  kill "$server" 2>/dev/null; wait "$server" 2>/dev/null
  grep -o "images [0-9]*/[0-9]*" "$dir/.dom.txt" || echo "images none"
  grep "CONSOLE" "$dir/.chromium.log" || true
  rm -rf "$dir/gx_check.html" "$dir/.chromium" "$dir/.dom.txt" "$dir/.chromium.log"
}
