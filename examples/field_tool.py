"""A field planning tool built on the Pontoon API, with the client generated from its contract.

What it does, in the order a planning tool would:

1. starts a webhook receiver and subscribes it to the events of assessments and permits;
2. submits a caution crossing (MLC 40 tracked on the hinged ribbon bridge) through the
   generated client;
3. follows the assessment's event stream (`text/event-stream`), drops it after the first
   event and resumes with `Last-Event-ID`, checking that no event is lost or repeated;
4. fetches the permit's signed document and verifies it offline, here in Python with the
   service's published Ed25519 key (nothing but the document and the key: what a tool at the
   bridge can do with no network), and checks that one changed byte fails;
5. waits for the webhook telling it the assessment succeeded and checks its signature with
   the Standard Webhooks reference library.

Run by `scripts/client-example.sh`, which generates the client from `openapi/openapi.yaml`
with openapi-python-client, starts a fresh server and sets:

    PONTOON_URL           the server's base URL
    PONTOON_KEY           an approver key (webhooks need the approver role)
    RECEIVER_PORT         a free loopback port for the webhook receiver

It exits non-zero, saying why, at the first thing that is not as the API promises.
"""

import base64
import hashlib
import http.server
import json
import os
import queue
import sys
import threading
import time

import httpx
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PublicKey
from cryptography.exceptions import InvalidSignature
from standardwebhooks.webhooks import Webhook, WebhookVerificationError

from pontoon_client import AuthenticatedClient
from pontoon_client.api.assessments import create_assessment, get_assessment
from pontoon_client.api.permits import get_permit_document, get_permit_signing_key
from pontoon_client.api.webhooks import create_webhook
from pontoon_client.models.assessment import Assessment
from pontoon_client.models.create_webhook_body import CreateWebhookBody
from pontoon_client.models.scenario_request import ScenarioRequest

BASE = os.environ["PONTOON_URL"]
KEY = os.environ["PONTOON_KEY"]
RECEIVER_PORT = int(os.environ["RECEIVER_PORT"])
TERMINAL = {"assessment.succeeded", "assessment.failed", "assessment.cancelled"}


def fail(message):
    print(f"field_tool: FAILED: {message}", file=sys.stderr)
    sys.exit(1)


# --- 1. the webhook receiver -------------------------------------------------------------

deliveries = queue.Queue()


class Receiver(http.server.BaseHTTPRequestHandler):
    def do_POST(self):
        length = int(self.headers.get("content-length", "0"))
        body = self.rfile.read(length)
        deliveries.put(({k.lower(): v for k, v in self.headers.items()}, body))
        self.send_response(204)
        self.end_headers()

    def log_message(self, *args):
        pass


receiver = http.server.ThreadingHTTPServer(("127.0.0.1", RECEIVER_PORT), Receiver)
threading.Thread(target=receiver.serve_forever, daemon=True).start()

client = AuthenticatedClient(base_url=BASE, token=KEY, raise_on_unexpected_status=True)

subscription = create_webhook.sync(
    client=client,
    body=CreateWebhookBody.from_dict(
        {
            "url": f"http://127.0.0.1:{RECEIVER_PORT}/pontoon",
            "event_types": ["assessment.succeeded", "permit.issued"],
            "description": "field tool example",
        }
    ),
)
if not hasattr(subscription, "secret"):
    fail(f"creating the webhook: {subscription}")
secret = subscription.secret
print(f"subscribed webhook {subscription.id} to {subscription.event_types}")

# --- 2. a caution crossing ---------------------------------------------------------------

request = ScenarioRequest.from_dict(
    {
        "bridge": "ribbon-84-hinged-steel",
        "vehicles": [{"vehicle_class": "MLC40T"}],
        "condition": "caution",
    }
)
created = create_assessment.sync(client=client, body=request)
if not isinstance(created, Assessment):
    fail(f"submitting the crossing: {created}")
assessment_id = created.id
print(f"submitted assessment {assessment_id} ({created.status})")

# --- 3. its event stream, dropped once and resumed ---------------------------------------


def read_events(last_event_id=None, stop_after=None):
    """The events of one connection to the stream: (id, type, data), until the stream ends,
    or until `stop_after` events have been read (the connection is then dropped)."""
    headers = {"Accept": "text/event-stream"}
    if last_event_id is not None:
        headers["Last-Event-ID"] = last_event_id
    events, fields = [], {}
    http_client = client.get_httpx_client()
    with http_client.stream(
        "GET", f"/v1/assessments/{assessment_id}/events", headers=headers, timeout=120
    ) as r:
        if r.status_code != 200:
            fail(f"event stream: HTTP {r.status_code}")
        if not r.headers["content-type"].startswith("text/event-stream"):
            fail(f"event stream: content-type {r.headers['content-type']}")
        for line in r.iter_lines():
            if line == "":
                if "data" in fields:
                    events.append(
                        (fields.get("id"), fields.get("event"), json.loads(fields["data"]))
                    )
                    if stop_after is not None and len(events) >= stop_after:
                        return events
                fields = {}
            elif line.startswith(":"):
                continue  # a heartbeat comment
            else:
                name, _, value = line.partition(":")
                fields[name] = value[1:] if value.startswith(" ") else value
    return events


first = read_events(stop_after=1)
print(f"stream: first event {first[0][1]} (id {first[0][0]}), connection dropped")
rest = read_events(last_event_id=first[0][0])
events = first + rest
ids = [int(e[0]) for e in events]
if ids != sorted(set(ids)):
    fail(f"event ids repeat or go backwards across the resume: {ids}")
# The whole stream from the start, in one connection, must be exactly what the two gave.
whole = read_events()
if [e[0] for e in whole] != [e[0] for e in events]:
    fail(f"resumed stream {ids} differs from the whole stream {[e[0] for e in whole]}")
final = events[-1]
if final[1] not in TERMINAL:
    fail(f"the stream ended on {final[1]}, not on a final status")
print(f"stream: {len(events)} events, ids {ids[0]}..{ids[-1]}, ended with {final[1]}")
if final[1] != "assessment.succeeded":
    fail(f"the assessment did not succeed: {final[2]}")

assessment = get_assessment.sync(client=client, id=assessment_id)
summary = assessment.summary.to_dict()
print(f"verdict {summary['verdict']} at {summary['freeboard_utilisation']:.3f} of the depth")
permit_id = summary.get("permit_id")
if not permit_id:
    fail("a GO caution crossing came back without a permit")

# --- 4. the permit, verified offline -----------------------------------------------------


def canonical(value):
    """The service's canonical JSON (sorted keys, no whitespace; numbers as the document
    writes them, since a signed document's numbers are already canonical)."""
    if isinstance(value, dict):
        return "{" + ",".join(
            json.dumps(k, ensure_ascii=False) + ":" + canonical(value[k]) for k in sorted(value)
        ) + "}"
    if isinstance(value, list):
        return "[" + ",".join(canonical(v) for v in value) + "]"
    if isinstance(value, RawNumber):
        return str(value)
    return json.dumps(value, ensure_ascii=False)


class RawNumber(str):
    """A JSON number kept as its text, so the bytes re-serialised are the bytes signed."""


def parse(text):
    return json.loads(text, parse_int=RawNumber, parse_float=RawNumber)


def verify_offline(exported, public_key_b64):
    public = base64.b64decode(public_key_b64)
    key_id = "ed25519:" + hashlib.sha256(public).digest()[:8].hex()
    if exported["key_id"] != key_id:
        return f"signed by {exported['key_id']}, not by {key_id}"
    message = b"pontoon-permit/1\n" + canonical(exported["document"]).encode()
    try:
        Ed25519PublicKey.from_public_bytes(public).verify(
            base64.b64decode(exported["signature"]), message
        )
    except InvalidSignature:
        return "the signature does not verify"
    return None


signing_key = get_permit_signing_key.sync(client=client)
document_response = get_permit_document.sync_detailed(client=client, id=permit_id)
document_text = document_response.content.decode()
exported = parse(document_text)
problem = verify_offline(exported, signing_key.public_key)
if problem:
    fail(f"permit {permit_id}: {problem}")
print(f"permit {permit_id} verified offline with key {signing_key.key_id}")
# One changed byte of the file: the last character of the permit id inside the document.
at = document_text.index(permit_id) + len(permit_id) - 1
flipped = "0" if document_text[at] != "0" else "1"
tampered = parse(document_text[:at] + flipped + document_text[at + 1 :])
if verify_offline(tampered, signing_key.public_key) is None:
    fail("a permit with one changed byte still verified")
print("permit with one changed byte: refused")

# --- 5. the webhook ----------------------------------------------------------------------

verifier = Webhook(secret)
seen = {}
deadline = time.monotonic() + 60
while "assessment.succeeded" not in seen:
    remaining = deadline - time.monotonic()
    if remaining <= 0:
        fail(f"no assessment.succeeded webhook within 60 s (got {sorted(seen)})")
    try:
        headers, body = deliveries.get(timeout=remaining)
    except queue.Empty:
        continue
    try:
        payload = verifier.verify(body, headers)
    except WebhookVerificationError as e:
        fail(f"a webhook failed Standard Webhooks verification: {e}")
    seen[payload["type"]] = (headers["webhook-id"], payload)
webhook_id, payload = seen["assessment.succeeded"]
if payload["data"].get("assessment_id") != assessment_id:
    fail(f"the webhook is about {payload['data'].get('id')}, not {assessment_id}")
print(f"webhook {webhook_id}: {payload['type']} for {assessment_id}, signature verified")
altered = body.replace(b"succeeded", b"cancelled") if body else b""
try:
    Webhook(secret).verify(altered + b" ", headers)
    fail("an altered webhook body verified")
except WebhookVerificationError:
    print("altered webhook body: refused")

receiver.shutdown()
print("field_tool: OK")
