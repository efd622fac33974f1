"""Schemathesis hooks for scripts/fuzz-api.sh (loaded through SCHEMATHESIS_HOOKS).

`negative_data_rejection_revalidated` is schemathesis's `negative_data_rejection` with one
question asked first: does the body that was sent really violate the published schema?

Schemathesis 4.32.5's coverage phase can label a body negative that is not. For an object
such as our `current` (with or without `additionalProperties: false`), it adds a made-up
property to the object's `required` list, fills it in, and then emits "Missing required
property: <made-up name>" by taking that property out again. What is sent is a valid
request, every property in range, and a 202 is the right answer (reproduced with `--phases
coverage --include-path /v1/assessments`). The check here validates such a body against the document the server
published (PONTOON_OPENAPI_JSON, fetched by the script before the run, not schemathesis's
copy) and passes it only when it conforms there. Every other negative case, and every case
whose query, path or headers are negative too, goes to the upstream check unchanged.
"""

import json
import os

import jsonschema_rs
import schemathesis
from schemathesis.core.parameters import ParameterLocation
from schemathesis.generation import GenerationMode
from schemathesis.specs.openapi.checks import negative_data_rejection

_DOCUMENT = None
_VALIDATORS = {}


def _document():
    global _DOCUMENT
    if _DOCUMENT is None:
        with open(os.environ["PONTOON_OPENAPI_JSON"], encoding="utf-8") as f:
            _DOCUMENT = json.load(f)
    return _DOCUMENT


def _body_validator(method, path, media_type):
    key = (method, path, media_type)
    if key not in _VALIDATORS:
        doc = _document()
        content = (
            doc.get("paths", {}).get(path, {}).get(method.lower(), {}).get("requestBody", {}).get("content", {})
        )
        schema = content.get(media_type, {}).get("schema")
        if schema is None:
            _VALIDATORS[key] = None
        else:
            # Local `#/components/...` references resolve against this root.
            root = dict(schema)
            root["components"] = doc.get("components", {})
            root["$schema"] = "https://json-schema.org/draft/2020-12/schema"
            _VALIDATORS[key] = jsonschema_rs.validator_for(root)
    return _VALIDATORS[key]


def _only_the_body_is_negative(case):
    meta = case.meta
    if meta is None or not meta.generation.mode.is_negative:
        return False
    negative = [loc for loc, info in meta.components.items() if info.mode == GenerationMode.NEGATIVE]
    return negative == [ParameterLocation.BODY]


@schemathesis.check
def negative_data_rejection_revalidated(ctx, response, case):
    if 200 <= response.status_code < 300 and _only_the_body_is_negative(case):
        validator = _body_validator(case.method, case.operation.path, case.media_type or "application/json")
        if validator is not None and validator.is_valid(case.body):
            # The request conforms to the published schema: accepting it is right.
            return None
    return negative_data_rejection(ctx, response, case)
