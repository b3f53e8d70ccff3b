#!/usr/bin/env bash
# scripts/plot_qlearning.py draws a PNG from a real (tiny) run folder.
set -euo pipefail
qlearn="$1"; root="$2"; tmp="$3"
rm -rf "$tmp"; mkdir -p "$tmp"
/usr/bin/python3 -c "import matplotlib" 2>/dev/null || { echo "python3-matplotlib missing"; exit 1; }
"$qlearn" train --config "$root/config/qlearning-10bins.yaml" --run-dir "$tmp/run" \
  --set qlearning.episodes=3000 --set qlearning.log_every_episodes=10 2> /dev/null
/usr/bin/python3 "$root/scripts/plot_qlearning.py" "$tmp/run" --label "10 bins" --out "$tmp/curve.png" > "$tmp/out.txt"
/usr/bin/python3 - "$tmp/curve.png" <<'PY'
import sys
data = open(sys.argv[1], "rb").read()
assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
assert len(data) > 5000, len(data)
PY
grep -q "10 bins" "$tmp/out.txt"
echo "plot ok"
