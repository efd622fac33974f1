"""Schemathesis hooks for scripts/fuzz-api.sh (loaded through SCHEMATHESIS_HOOKS).

`negative_data_rejection_revalidated` is schemathesis's `negative_data_rejection` with one
question asked first: does the request the server received really violate the published
schema? Two things make schemathesis 4.32.5 label a request negative that is not:

- Bodies. The coverage phase can label a body negative that is not. For an object such as
  our `current` (with or without `additionalProperties: false`), it adds a made-up property
  to the object's `required` list, fills it in, and then emits "Missing required property:
  <made-up name>" by taking that property out again. What is sent is a valid request, every
  property in range, and a 202 is the right answer (reproduced with `--phases coverage
  --include-path /v1/assessments`).
- Header whitespace. A header value such as 255 characters and a trailing space violates
  `maxLength: 255` as schemathesis wrote it, but whitespace around a field value is not part
  of the value (RFC 9110, section 5.5) and the server's HTTP parser drops it before any
  handler sees it: the server received 255 characters. The check compares the value without
  its surrounding spaces and tabs.

The check validates such a request against the document the server published
(PONTOON_OPENAPI_JSON, fetched by the script before the run, not schemathesis's copy) and
passes it only when every negative part conforms there. Every other negative case, and every
case whose query or path is negative too, goes to the upstream check unchanged.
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


def _validator(key, schema):
    if key not in _VALIDATORS:
        if schema is None:
            _VALIDATORS[key] = None
        else:
            # Local `#/components/...` references resolve against this root.
            root = dict(schema)
            root["components"] = _document().get("components", {})
            root["$schema"] = "https://json-schema.org/draft/2020-12/schema"
            _VALIDATORS[key] = jsonschema_rs.validator_for(root)
    return _VALIDATORS[key]


def _operation(method, path):
    return _document().get("paths", {}).get(path, {}).get(method.lower(), {})


def _body_conforms(case):
    media_type = case.media_type or "application/json"
    content = _operation(case.method, case.operation.path).get("requestBody", {}).get("content", {})
    schema = content.get(media_type, {}).get("schema")
    validator = _validator(("body", case.method, case.operation.path, media_type), schema)
    return validator is not None and validator.is_valid(case.body)


def _headers_conform(case):
    """Every documented header, as the server receives it (without surrounding whitespace),
    conforms to its schema; a required one is present."""
    sent = {k.lower(): v for k, v in (case.headers or {}).items()}
    for param in _operation(case.method, case.operation.path).get("parameters", []):
        if param.get("in") != "header":
            continue
        name = param["name"]
        value = sent.get(name.lower())
        if value is None:
            if param.get("required"):
                return False
            continue
        if not isinstance(value, str):
            return False
        validator = _validator(("header", case.method, case.operation.path, name), param.get("schema"))
        if validator is None or not validator.is_valid(value.strip(" \t")):
            return False
    return True


_SCREENS = {
    ParameterLocation.BODY: _body_conforms,
    ParameterLocation.HEADER: _headers_conform,
}


def _negative_parts(case):
    meta = case.meta
    if meta is None or not meta.generation.mode.is_negative:
        return None
    return [loc for loc, info in meta.components.items() if info.mode == GenerationMode.NEGATIVE]


@schemathesis.check
def negative_data_rejection_revalidated(ctx, response, case):
    if 200 <= response.status_code < 300:
        negative = _negative_parts(case)
        if negative and all(loc in _SCREENS for loc in negative) and all(_SCREENS[loc](case) for loc in negative):
            # The request the server received conforms to the published schema: accepting
            # it is right.
            return None
    return negative_data_rejection(ctx, response, case)
