#!/usr/bin/env bash
# The generated client's example: a typed Python client generated afresh from
# openapi/openapi.yaml by openapi-python-client (PyPI), and examples/field_tool.py run with it
# against a freshly started server (submit a caution crossing, follow its event stream, verify
# the permit offline, receive the signed webhook). Exits non-zero when the generator rejects
# the document, warns about any part of it, or the example fails.
#
# Uses PONTOON_BIN when set (CI passes the binary `cargo test` built), else builds it.
set -euo pipefail
cd "$(dirname "$0")/.."

GENERATOR_VERSION="0.29.1"
VENV=target/client-venv
PINS=("openapi-python-client==$GENERATOR_VERSION" "ruff==0.17.8" "httpx==0.28.1" "attrs==26.1.0"
      "python-dateutil==2.9.0.post0" "standardwebhooks==1.1.0" "cryptography==51.0.1")
if [ ! -x "$VENV/bin/openapi-python-client" ] || ! "$VENV/bin/openapi-python-client" --version 2>/dev/null | grep -q "$GENERATOR_VERSION"; then
  echo "== installing openapi-python-client $GENERATOR_VERSION into $VENV"
  python3 -m venv "$VENV"
  timeout 600 "$VENV/bin/pip" install --quiet "${PINS[@]}"
fi

if [ -z "${PONTOON_BIN:-}" ]; then
  cargo build --quiet --bin pontoon
  PONTOON_BIN=target/debug/pontoon
fi

WORK="$(mktemp -d)"
SERVER_PID=""
cleanup() {
  if [ -n "$SERVER_PID" ]; then kill "$SERVER_PID" 2>/dev/null || true; wait "$SERVER_PID" 2>/dev/null || true; fi
  rm -rf "$WORK"
}
trap cleanup EXIT

echo "== generating the client from openapi/openapi.yaml"
# The generator runs ruff on what it writes (its post hooks): the venv's ruff, on PATH.
PATH="$PWD/$VENV/bin:$PATH" "$VENV/bin/openapi-python-client" generate \
  --path openapi/openapi.yaml --meta none --output-path "$WORK/client/pontoon_client" \
  >"$WORK/generate.log" 2>&1 || { cat "$WORK/generate.log"; exit 1; }
cat "$WORK/generate.log"
if grep -qi "warning" "$WORK/generate.log"; then
  echo "the generator warned about the document (above): parts of the client may be missing"; exit 1
fi

free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1]); s.close()'; }
PORT="$(free_port)"
RECEIVER_PORT="$(free_port)"
BASE="http://127.0.0.1:$PORT"
DB_URL="sqlite://$WORK/example.db"
API_KEY="$("$PONTOON_BIN" keys --database-url "$DB_URL" create --role approver --name field-tool)"

echo "== starting $PONTOON_BIN on $BASE"
# Webhooks may go to this loopback receiver only (loopback is refused unless allow-listed).
PONTOON_WEBHOOK_ALLOWED_HOSTS="127.0.0.1:$RECEIVER_PORT" PONTOON_WORKERS=1 \
  "$PONTOON_BIN" serve --addr "127.0.0.1:$PORT" --database-url "$DB_URL" \
  >"$WORK/server.log" 2>&1 &
SERVER_PID=$!
for _ in $(seq 1 100); do
  if python3 -c "import urllib.request; urllib.request.urlopen('$BASE/v1/health', timeout=1)" 2>/dev/null; then break; fi
  if ! kill -0 "$SERVER_PID" 2>/dev/null; then echo "server exited:"; cat "$WORK/server.log"; exit 1; fi
  sleep 0.1
done

echo "== examples/field_tool.py"
status=0
PYTHONPATH="$WORK/client" PONTOON_URL="$BASE" PONTOON_KEY="$API_KEY" RECEIVER_PORT="$RECEIVER_PORT" \
  timeout 600 "$VENV/bin/python" examples/field_tool.py || status=$?
if [ "$status" -ne 0 ]; then echo "server log (last 40 lines):"; tail -40 "$WORK/server.log"; fi
exit "$status"
