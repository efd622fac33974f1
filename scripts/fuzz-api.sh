#!/usr/bin/env bash
# API fuzz pass: schemathesis (PyPI) against the OpenAPI document of a freshly started server.
#
# Builds the binary (unless PONTOON_BIN names one), installs schemathesis into a venv under
# target/ (once), starts `pontoon serve` on a free loopback port with a fresh database, runs a
# bounded pass (FUZZ_MAX_TIME seconds, default 120; FUZZ_MAX_EXAMPLES per operation, default
# 25; FUZZ_SEED, default 8) and exits non-zero on any 5xx, any response outside the documented
# schema, status code or content type, and on any request schemathesis labels
# schema-violating that the server accepts (for a case negative in its body or headers alone,
# once scripts/fuzz_hooks.py has confirmed that what the server received violates the
# published document).
# Requests carry `Authorization: Bearer $FUZZ_API_KEY`; without FUZZ_API_KEY
# the script creates an approver key in the fresh database (`pontoon keys create`).
set -euo pipefail
cd "$(dirname "$0")/.."

SCHEMATHESIS_VERSION="4.32.5"
MAX_TIME="${FUZZ_MAX_TIME:-120}"
MAX_EXAMPLES="${FUZZ_MAX_EXAMPLES:-25}"
# The one place the credential goes (empty: no Authorization header).
API_KEY="${FUZZ_API_KEY:-}"

VENV=target/fuzz-venv
if [ ! -x "$VENV/bin/schemathesis" ] || ! "$VENV/bin/schemathesis" --version 2>/dev/null | grep -q "$SCHEMATHESIS_VERSION"; then
  echo "== installing schemathesis $SCHEMATHESIS_VERSION into $VENV"
  python3 -m venv "$VENV"
  timeout 600 "$VENV/bin/pip" install --quiet "schemathesis==$SCHEMATHESIS_VERSION"
fi

if [ -z "${PONTOON_BIN:-}" ]; then
  cargo build --quiet --bin pontoon
  PONTOON_BIN=target/debug/pontoon
fi

WORK="$(mktemp -d)"
PORT="$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1]); s.close()')"
BASE="http://127.0.0.1:$PORT"
SERVER_PID=""
cleanup() {
  if [ -n "$SERVER_PID" ]; then kill "$SERVER_PID" 2>/dev/null || true; wait "$SERVER_PID" 2>/dev/null || true; fi
  rm -rf "$WORK"
}
trap cleanup EXIT

DB_URL="sqlite://$WORK/fuzz.db"
if [ -z "$API_KEY" ]; then
  # API keys are on: an approver key for the fuzzer, created before the server starts.
  API_KEY="$("$PONTOON_BIN" keys --database-url "$DB_URL" create --role approver --name fuzz)"
fi

echo "== starting $PONTOON_BIN on $BASE"
# The per-key rate limit has its own tests (tests/service_auth.rs); here it would turn most of
# the fuzzer's requests into 429s and hide the handlers behind it.
PONTOON_RATE_LIMIT_PER_S=1000000 PONTOON_RATE_LIMIT_BURST=1000000 PONTOON_WORKERS=1 PONTOON_MAX_QUEUED=50 PONTOON_JOB_TIMEOUT=60s \
  "$PONTOON_BIN" serve --addr "127.0.0.1:$PORT" --database-url "$DB_URL" \
  >"$WORK/server.log" 2>&1 &
SERVER_PID=$!
for _ in $(seq 1 100); do
  if python3 -c "import urllib.request,sys; urllib.request.urlopen('$BASE/v1/health', timeout=1)" 2>/dev/null; then break; fi
  if ! kill -0 "$SERVER_PID" 2>/dev/null; then echo "server exited:"; cat "$WORK/server.log"; exit 1; fi
  sleep 0.1
done

AUTH=()
if [ -n "$API_KEY" ]; then AUTH=(-H "Authorization: Bearer $API_KEY"); fi

# The document as the server publishes it, for the hooks' own validation of bodies labelled
# negative (scripts/fuzz_hooks.py explains the false positive it screens out).
python3 - "$BASE/v1/openapi.json" "$WORK/openapi.json" "$API_KEY" <<'PY'
import sys, urllib.request
req = urllib.request.Request(sys.argv[1])
if sys.argv[3]:
    req.add_header("Authorization", "Bearer " + sys.argv[3])
with urllib.request.urlopen(req, timeout=10) as r, open(sys.argv[2], "wb") as out:
    out.write(r.read())
PY

echo "== schemathesis (at most ${MAX_TIME}s, ${MAX_EXAMPLES} examples per operation)"
status=0
PYTHONPATH="$PWD/scripts${PYTHONPATH:+:$PYTHONPATH}" SCHEMATHESIS_HOOKS=fuzz_hooks PONTOON_OPENAPI_JSON="$WORK/openapi.json" \
timeout $((MAX_TIME + 120)) "$VENV/bin/schemathesis" run "$BASE/v1/openapi.json" \
  --url "$BASE" "${AUTH[@]}" \
  --checks "${FUZZ_CHECKS:-not_a_server_error,status_code_conformance,content_type_conformance,response_schema_conformance,negative_data_rejection_revalidated}" \
  --phases examples,coverage,fuzzing,stateful \
  --max-examples "$MAX_EXAMPLES" --max-time "$MAX_TIME" --workers 1 \
  --request-timeout 30 --seed "${FUZZ_SEED:-8}" --no-color --suppress-health-check all || status=$?

if ! kill -0 "$SERVER_PID" 2>/dev/null; then
  echo "the server died during the fuzz run:"; tail -50 "$WORK/server.log"; exit 1
fi
if grep -q "panicked" "$WORK/server.log"; then
  echo "the server logged a panic:"; grep -B2 -A5 "panicked" "$WORK/server.log" | head -40; exit 1
fi
exit "$status"
