openapi: 3.1.0
info:
  title: Pontoon crossing-assessment service
  version: 0.1.0
  description: |
    Decides whether a vehicle column may cross a floating (ribbon) bridge. Submit a crossing
    (`POST /v1/assessments`), poll it until it has `succeeded`, read the verdict and the full
    result, and check permits before a crossing. Every 4xx and 5xx answer is an RFC 9457
    `application/problem+json` body; 4xx bodies list `errors: [{field, message}]`.
    Units are in every field name (`speed_kmh`, `max_deflection_m`, `max_moment_knm`).

    Every route except `/v1/health` and `/v1/ready` needs an API key sent as
    `Authorization: Bearer <key>` (401 without a valid one, 403 when the key's role does not
    allow the route, 429 with `Retry-After` when the key's rate limit is used up). Roles:
    `viewer` reads; `planner` also submits assessments, registers bridges and cancels its own
    jobs; `approver` also revokes permits, manages keys, cancels any job and reads the audit.
    Permits are signed with Ed25519 (`/v1/permit-signing-key`).
servers:
  - url: http://127.0.0.1:8080
tags:
  - name: assessments
  - name: studies
  - name: bridges
  - name: permits
  - name: vehicle-classes
  - name: service
  - name: access
  - name: webhooks
security:
  - bearer: []
paths:
  /v1/assessments:
    post:
      tags: [assessments]
      operationId: createAssessment
      summary: Queue a crossing assessment
      description: |
        Validates the whole request (and every bounding case its permit needs) and queues it.
        By default the job also solves every speed on a 2.5 km/h grid below the requested one,
        the mirrored eccentricity and, for convoys, the single vehicle; the verdict is the worst
        case's. `"verify_envelope": false` solves the requested crossing only.

        Work is bounded before a job is queued (docs/service.md, "Limits"); a request beyond
        any limit is a 422 naming the limit and the request's value: speed_kmh >= 1; at most 20
        vehicles per request, 100 vehicles and 500 axles in the column (vehicles × convoy.count),
        20,000 elements, 400 cases per job, 5,000,000 time steps per case, 20,000,000 axles ×
        stepped DOFs, 500,000 static placements × nodes per case and 5·10¹⁰ work units
        (Σ steps × (stepped DOFs + axles²)) per job. A full queue (PONTOON_MAX_QUEUED, default
        1000 queued submissions, assessments and studies) is a 503 with Retry-After. JSON bodies need
        `Content-Type: application/json` (415) and must arrive within the body timeout (408);
        no field may be null (omit it for its default).
      parameters:
        - name: Idempotency-Key
          in: header
          required: false
          description: Same key and same body replay the first response; same key and a
            different body are a 422; a retry while the first request is processed is a 409.
            At most 255 characters as sent, visible ASCII, optionally in double quotes (the
            structured-header string form); anything else is a 400.
          schema: {type: string, minLength: 1, maxLength: 255}
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/ScenarioRequest'}
            example:
              bridge: ribbon-84-hinged-steel
              vehicles: [{mass_t: 40, axle_count: 2, axle_spacing_m: 4}]
              speed_kmh: 10
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimitedOrKeyQueueFull'}
        '202':
          description: Queued.
          headers:
            Location: {schema: {type: string}, description: 'The job: /v1/assessments/{id}'}
            Retry-After: {schema: {type: integer}, description: Seconds before polling.}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Assessment'}
          links:
            GetAssessment: {operationId: getAssessment, parameters: {id: '$response.body#/id'}}
            GetAssessmentResult: {operationId: getAssessmentResult, parameters: {id: '$response.body#/id'}}
            GetAssessmentReport: {operationId: getAssessmentReport, parameters: {id: '$response.body#/id'}}
            CancelAssessment: {operationId: cancelAssessment, parameters: {id: '$response.body#/id'}}
        '400': {$ref: '#/components/responses/Problem'}
        '408': {$ref: '#/components/responses/Problem'}
        '409': {$ref: '#/components/responses/Problem'}
        '413': {$ref: '#/components/responses/Problem'}
        '415': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
        '503':
          description: The queue is full; retry after `Retry-After` seconds.
          headers:
            Retry-After: {schema: {type: integer}, description: Seconds before retrying.}
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
    get:
      tags: [assessments]
      operationId: listAssessments
      summary: List assessments, newest first
      parameters:
        - {name: status, in: query, schema: {type: string, enum: [queued, running, succeeded, failed, cancelled]}}
        - {name: bridge, in: query, schema: {type: string, minLength: 1}}
        - {name: verdict, in: query, schema: {type: string, enum: [GO, NO-GO]}}
        - {$ref: '#/components/parameters/page_size'}
        - {$ref: '#/components/parameters/page_token'}
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: One page.
          content:
            application/json:
              schema:
                type: object
                properties:
                  items: {type: array, items: {$ref: '#/components/schemas/Assessment'}}
                  next_page_token: {type: [string, 'null']}
        '400': {$ref: '#/components/responses/Problem'}
  /v1/assessments/{id}:
    get:
      tags: [assessments]
      operationId: getAssessment
      summary: Status, progress, timestamps, request and (when done) the summary
      parameters: [{$ref: '#/components/parameters/id'}]
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: |
            The assessment. `Retry-After` is set while it is queued or running. A client that
            asks for `text/html` before `application/json` in `Accept` (a browser) gets the HTML
            report of a succeeded assessment instead, as `GET /v1/assessments/{id}/report`.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Assessment'}
            text/html:
              schema: {type: string}
        '404': {$ref: '#/components/responses/Problem'}
  /v1/assessments/{id}/report:
    get:
      tags: [assessments]
      operationId: getAssessmentReport
      summary: The report of a succeeded assessment as one self-contained HTML page
      description: |
        The verdict in words, the governing case, the deflection and deck-edge envelopes
        against the freeboard budget line, the moment envelope, the mid-span and vehicle
        acceleration histories, the hull's lift-off region, and every solved case. Inline SVG
        and style only (no scripts, nothing fetched: the `Content-Security-Policy` forbids it);
        readable offline and printable. `pontoon assess FILE --report out.html` writes the same
        page.
      parameters: [{$ref: '#/components/parameters/id'}]
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: The page.
          content:
            text/html:
              schema: {type: string}
        '404':
          description: Unknown id, or the assessment has not succeeded (yet).
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
  /v1/assessments/{id}/events:
    get:
      tags: [assessments]
      operationId: streamAssessmentEvents
      summary: The assessment's events as a stream (`text/event-stream`)
      description: |
        Server-sent events from the service's event log: the assessment's status changes
        (queued, running, succeeded, failed, cancelled), its progress (at most one event per whole percent) and, last, the final
        event with the summary; then the stream ends. Each event's `id` is its sequence number
        in the log: reconnect with `Last-Event-ID` set to the last id received and the stream
        goes on after it, losing and repeating nothing (a browser's `EventSource` does this by
        itself). Each event's `event` is its type and its `data` one JSON object,
        `{"type": …, "timestamp": …, "data": {…}}` (the webhook body of the same event). A
        comment line (`: heartbeat`) every `PONTOON_EVENT_HEARTBEAT` (15 s) keeps proxies open.
        Readable by every role that reads the assessment; one key holds at most 8 open streams on
        one node (429 with `Retry-After` beyond).
      parameters:
        - {$ref: '#/components/parameters/id'}
        - {name: Last-Event-ID, in: header, required: false, description: Resume after this event id (a whole number ≥ 0)., schema: {type: string, pattern: '^[0-9]{1,18}$'}}
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429':
          description: The key's rate limit is used up, or it holds as many open event streams as one key may.
          headers:
            Retry-After: {schema: {type: integer}, description: Seconds until a request is allowed.}
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
        '200':
          description: The stream (`id`, `event` and `data` lines; `data` is one JSON object as described above).
          content:
            text/event-stream:
              schema:
                description: One event of the stream (its `id`, `event` and `data` fields); `data` is the JSON object described above, as text.
                type: object
                required: [data]
                properties:
                  id: {type: string, pattern: '^[0-9]+$'}
                  event: {type: string}
                  data: {type: string}
                  retry: {type: integer, minimum: 0}
        '400': {$ref: '#/components/responses/Problem'}
        '404':
          description: No assessment with this id.
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
  /v1/assessments/{id}/result:
    get:
      tags: [assessments]
      operationId: getAssessmentResult
      summary: The full result (envelopes, histories) of the governing case, or of `case`
      parameters:
        - {$ref: '#/components/parameters/id'}
        - {name: case, in: query, description: Case index (0 is the requested crossing)., schema: {type: integer, minimum: 0, maximum: 10000}}
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: The solver's Outcome plus `assessment_id` and `case`.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Outcome'}
        '400': {$ref: '#/components/responses/Problem'}
        '404':
          description: Unknown id, unknown case, or the assessment has not succeeded (yet).
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
  /v1/assessments/{id}/cancel:
    post:
      tags: [assessments]
      operationId: cancelAssessment
      summary: Cancel a queued or running assessment
      parameters: [{$ref: '#/components/parameters/id'}]
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: The job was queued and is now cancelled.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Assessment'}
        '202':
          description: The job is running; its worker stops within a heartbeat.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Assessment'}
        '404': {$ref: '#/components/responses/Problem'}
        '409': {$ref: '#/components/responses/Problem'}
  /v1/capacity-studies:
    post:
      tags: [studies]
      operationId: createCapacityStudy
      summary: Queue a capacity study (the bridge's crossing card)
      description: |
        Per vehicle class × condition × current: the highest grid speed such that the
        assessment at it and at every lower grid speed is GO (each assessment is exactly what
        `POST /v1/assessments` with `{bridge, vehicles: [{vehicle_class}], condition, speed_kmh,
        current}` solves, its robust verdict), capped by the condition's own limit; under
        `normal` with `spacings_m`, the same for a column at each grid gap (up to the vehicle
        alone's permitted speed), and the (gap, speed) that moves the most vehicles per hour.
        The card names the heaviest tracked and wheeled class permitted per condition and
        current. A succeeded study issues a signed permit for each permitted class ×
        condition × current (and each permitted column); `GET /v1/permits/check` answers from them.

        Every line's most demanding assessments are planned and priced before the study is
        queued: at most 64 classes, 4 currents (0–5 m/s), 12 spacings (1–1000 m), 400 lines,
        20,000 assessments and 4·10¹³ work units per study; speed_step_kmh 1–10,
        max_speed_kmh up to 120 (docs/service.md, "Capacity studies"). A key may hold
        PONTOON_MAX_QUEUED_CROSSINGS_PER_KEY (default 300,000) expected crossings queued or
        running: a study needing more alone is a 422, one that would pass it beside the key's
        other work a 429 with Retry-After.
      parameters:
        - name: Idempotency-Key
          in: header
          required: false
          description: Same key and same body replay the first response; same key and a
            different body are a 422; a retry while the first request is processed is a 409.
            At most 255 characters as sent, visible ASCII, optionally in double quotes (the
            structured-header string form); anything else is a 400.
          schema: {type: string, minLength: 1, maxLength: 255}
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/StudyRequest'}
            example:
              bridge: ribbon-84-hinged-steel
              vehicle_classes: [MLC40T, MLC70T, MLC40W]
              conditions: [normal, risk]
              currents_ms: [0, 1.5]
              spacings_m: [20, 30.5, 45]
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimitedOrKeyQueueFull'}
        '202':
          description: Queued.
          headers:
            Location: {schema: {type: string}, description: 'The study: /v1/capacity-studies/{id}'}
            Retry-After: {schema: {type: integer}, description: Seconds before polling.}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Study'}
          links:
            GetCapacityStudy: {operationId: getCapacityStudy, parameters: {id: '$response.body#/id'}}
            GetCapacityStudyReport: {operationId: getCapacityStudyReport, parameters: {id: '$response.body#/id'}}
            CancelCapacityStudy: {operationId: cancelCapacityStudy, parameters: {id: '$response.body#/id'}}
        '400': {$ref: '#/components/responses/Problem'}
        '408': {$ref: '#/components/responses/Problem'}
        '409': {$ref: '#/components/responses/Problem'}
        '413': {$ref: '#/components/responses/Problem'}
        '415': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
        '503': {$ref: '#/components/responses/Problem'}
    get:
      tags: [studies]
      operationId: listCapacityStudies
      summary: List capacity studies, oldest first
      parameters:
        - {name: status, in: query, schema: {type: string, enum: [queued, running, succeeded, failed, cancelled]}}
        - {name: bridge, in: query, schema: {type: string, minLength: 1}}
        - {$ref: '#/components/parameters/page_size'}
        - {$ref: '#/components/parameters/page_token'}
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: One page.
          content:
            application/json:
              schema:
                type: object
                properties:
                  items: {type: array, items: {$ref: '#/components/schemas/Study'}}
                  next_page_token: {type: [string, 'null']}
        '400': {$ref: '#/components/responses/Problem'}
  /v1/capacity-studies/{id}:
    get:
      tags: [studies]
      operationId: getCapacityStudy
      summary: Status, progress (lines done of lines), request and (when done) the result
      parameters: [{$ref: '#/components/parameters/id'}]
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: The study. `Retry-After` is set while it is queued or running.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Study'}
        '404': {$ref: '#/components/responses/Problem'}
  /v1/capacity-studies/{id}/cancel:
    post:
      tags: [studies]
      operationId: cancelCapacityStudy
      summary: Cancel a queued or running study (running lines stop within a heartbeat)
      parameters: [{$ref: '#/components/parameters/id'}]
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: Cancelled.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Study'}
        '404': {$ref: '#/components/responses/Problem'}
        '409': {$ref: '#/components/responses/Problem'}
  /v1/capacity-studies/{id}/events:
    get:
      tags: [studies]
      operationId: streamCapacityStudyEvents
      summary: The capacity study's events as a stream (`text/event-stream`)
      description: |
        Server-sent events from the service's event log: the capacity study's status changes
        (queued, running, succeeded, failed, cancelled), its progress (at most one event per whole percent) and, last, the final
        event with the summary; then the stream ends. Each event's `id` is its sequence number
        in the log: reconnect with `Last-Event-ID` set to the last id received and the stream
        goes on after it, losing and repeating nothing (a browser's `EventSource` does this by
        itself). Each event's `event` is its type and its `data` one JSON object,
        `{"type": …, "timestamp": …, "data": {…}}` (the webhook body of the same event). A
        comment line (`: heartbeat`) every `PONTOON_EVENT_HEARTBEAT` (15 s) keeps proxies open.
        Readable by every role that reads the capacity study; one key holds at most 8 open streams on
        one node (429 with `Retry-After` beyond).
      parameters:
        - {$ref: '#/components/parameters/id'}
        - {name: Last-Event-ID, in: header, required: false, description: Resume after this event id (a whole number ≥ 0)., schema: {type: string, pattern: '^[0-9]{1,18}$'}}
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429':
          description: The key's rate limit is used up, or it holds as many open event streams as one key may.
          headers:
            Retry-After: {schema: {type: integer}, description: Seconds until a request is allowed.}
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
        '200':
          description: The stream (`id`, `event` and `data` lines; `data` is one JSON object as described above).
          content:
            text/event-stream:
              schema:
                description: One event of the stream (its `id`, `event` and `data` fields); `data` is the JSON object described above, as text.
                type: object
                required: [data]
                properties:
                  id: {type: string, pattern: '^[0-9]+$'}
                  event: {type: string}
                  data: {type: string}
                  retry: {type: integer, minimum: 0}
        '400': {$ref: '#/components/responses/Problem'}
        '404':
          description: No capacity study with this id.
          content:
            application/problem+json:
              schema: {$ref: '#/components/schemas/Problem'}
  /v1/capacity-studies/{id}/report:
    get:
      tags: [studies]
      operationId: getCapacityStudyReport
      summary: The crossing card of a succeeded study as one self-contained HTML page
      description: |
        Per condition and current the heaviest tracked and wheeled class permitted, then each
        class's permitted speed, utilisation, DAF and convoy spacing, with inline SVG plots
        (no scripts, nothing fetched). A QR code holds the signed card reference (`PNC1.`:
        the bridge, the study, the SHA-256 of the card document `/v1/bridges/{id}/card/document`
        serves, its validity, the key), which `pontoon card verify` checks. `GET /v1/bridges/{id}/card` with `Accept: text/html`
        returns the same page for the bridge's latest study.
      parameters: [{$ref: '#/components/parameters/id'}]
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: The page.
          content:
            text/html:
              schema: {type: string}
        '404': {$ref: '#/components/responses/Problem'}
  /v1/bridges/{id}/card:
    get:
      tags: [studies]
      operationId: getBridgeCard
      summary: The latest succeeded capacity study's card for a bridge (`Accept text/html` → its page)
      parameters: [{$ref: '#/components/parameters/id'}]
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: The card and the class results it was chosen from.
          content:
            application/json:
              schema:
                type: object
                properties:
                  bridge: {type: string}
                  study_id: {type: string}
                  finished_at: {type: string, format: date-time}
                  request: {$ref: '#/components/schemas/StudyRequest'}
                  card: {type: array, items: {$ref: '#/components/schemas/CardEntry'}}
                  classes: {type: array, items: {$ref: '#/components/schemas/StudyClass'}}
            text/html:
              schema: {type: string}
        '404': {$ref: '#/components/responses/Problem'}
  /v1/bridges:
    get:
      tags: [bridges]
      operationId: listBridges
      summary: The read-only presets, then registered bridges; with `bbox` or as GeoJSON, the registered bridges with a site
      description: |
        Without `bbox` and as JSON: the presets (which have no site), then the registered
        bridges by id. With `bbox`, or with `Accept: application/geo+json`: only registered
        bridges whose site lies in the box (edges included; the whole globe without `bbox`),
        by id. As `application/geo+json` the page is an RFC 7946 FeatureCollection: one Point
        Feature per bridge at [longitude_deg, latitude_deg], its properties the site and the
        bridge's current card (the latest succeeded capacity study's heaviest tracked and
        wheeled class per condition and current, or null without one); bridges without a
        site are left out. `next_page_token` is a foreign member of the collection.
      parameters:
        - {$ref: '#/components/parameters/page_size'}
        - {$ref: '#/components/parameters/page_token'}
        - name: bbox
          in: query
          required: false
          description: |
            `min_lon,min_lat,max_lon,max_lat` in WGS 84 degrees (RFC 7946 order): longitudes
            from -180 to 180, latitudes from -90 to 90, min_lat <= max_lat. min_lon > max_lon
            is a box across the antimeridian (min_lon to 180 and -180 to max_lon). Anything
            else is a 422 naming `bbox`.
          schema:
            type: string
            pattern: '^-?[0-9.]+,-?[0-9.]+,-?[0-9.]+,-?[0-9.]+$'
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: One page.
          content:
            application/json:
              schema:
                type: object
                properties:
                  items: {type: array, items: {$ref: '#/components/schemas/Bridge'}}
                  next_page_token: {type: [string, 'null']}
            application/geo+json:
              schema: {$ref: '#/components/schemas/BridgeFeatureCollection'}
        '400': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
    post:
      tags: [bridges]
      operationId: registerBridge
      summary: Register a custom bridge (immutable once registered)
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              required: [bridge]
              additionalProperties: false
              properties:
                id: {type: string, pattern: '^[a-z0-9][a-z0-9._-]{0,63}$'}
                bridge: {$ref: '#/components/schemas/BridgeSpec'}
                site: {$ref: '#/components/schemas/BridgeSiteSpec'}
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '201':
          description: Registered.
          headers:
            Location: {schema: {type: string}}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Bridge'}
          links:
            GetBridge: {operationId: getBridge, parameters: {id: '$response.body#/id'}}
            GetBridgeCard: {operationId: getBridgeCard, parameters: {id: '$response.body#/id'}}
        '400': {$ref: '#/components/responses/Problem'}
        '409': {$ref: '#/components/responses/Problem'}
        '408': {$ref: '#/components/responses/Problem'}
        '415': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
  /v1/bridges/{id}/site:
    put:
      tags: [bridges]
      operationId: putBridgeSite
      summary: Set or replace a registered bridge's site (planner, as registering it)
      description: |
        The site is where the bridge stands, not what it is: it may change while the bridge
        row (which permits refer to) stays immutable. Presets have no site (409: register
        the bridge under an id of its own); an unknown id is a 404. Audited as `bridge.site`.
      parameters: [{$ref: '#/components/parameters/id'}]
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: '#/components/schemas/BridgeSiteSpec'}
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: The site as stored.
          content:
            application/json:
              schema:
                type: object
                properties:
                  id: {type: string}
                  site: {$ref: '#/components/schemas/BridgeSite'}
        '400': {$ref: '#/components/responses/Problem'}
        '404': {$ref: '#/components/responses/Problem'}
        '408': {$ref: '#/components/responses/Problem'}
        '409': {$ref: '#/components/responses/Problem'}
        '415': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
  /v1/bridges/{id}/card/document:
    get:
      tags: [studies]
      operationId: getBridgeCardDocument
      summary: The bridge's current crossing card as one signed document (for `pontoon card verify`)
      description: |
        The latest succeeded capacity study's card: every class × condition × current's
        verdict and limit, the heaviest tracked and wheeled class per condition and current,
        the bridge's id and hash, the study, `issued_at` (the study's end) and `valid_until`
        (plus the permit validity), and the key id. `signature` is Ed25519 (base64) over
        `pontoon-card/1` + newline + the document as canonical JSON (keys sorted, no
        whitespace), signed by the node that serves it; the same node serves the same bytes.
      parameters: [{$ref: '#/components/parameters/id'}]
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: The signed card.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SignedCard'}
        '404': {$ref: '#/components/responses/Problem'}
  /v1/bridges/{id}:
    get:
      tags: [bridges]
      operationId: getBridge
      summary: A preset or registered bridge
      parameters: [{$ref: '#/components/parameters/id'}]
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: The bridge.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Bridge'}
        '404': {$ref: '#/components/responses/Problem'}
  /v1/vehicle-classes:
    get:
      tags: [vehicle-classes]
      operationId: listVehicleClasses
      summary: The STANAG 2021 hypothetical vehicles (MLC classes), tracked and wheeled
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: The whole catalogue.
          content:
            application/json:
              schema:
                type: object
                properties:
                  items: {type: array, items: {$ref: '#/components/schemas/VehicleClass'}}
  /v1/vehicle-classes/{id}:
    get:
      tags: [vehicle-classes]
      operationId: getVehicleClass
      summary: One vehicle class, e.g. MLC70T or MLC70W
      parameters: [{$ref: '#/components/parameters/id'}]
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: The class, its axle loads and spacings and which values are interpolated.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/VehicleClass'}
        '404': {$ref: '#/components/responses/Problem'}
  /v1/permits:
    get:
      tags: [permits]
      operationId: listPermits
      summary: Permits issued by GO assessments, newest first
      parameters:
        - {name: bridge, in: query, schema: {type: string, minLength: 1}}
        - {name: vehicle, in: query, description: Vehicle id (veh-…)., schema: {type: string, minLength: 1}}
        - {name: vehicle_class, in: query, description: Reserved for vehicle classes., schema: {type: string, minLength: 1}}
        - {name: valid_now, in: query, schema: {type: boolean}}
        - {$ref: '#/components/parameters/page_size'}
        - {$ref: '#/components/parameters/page_token'}
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: One page.
          content:
            application/json:
              schema:
                type: object
                properties:
                  items: {type: array, items: {$ref: '#/components/schemas/Permit'}}
                  next_page_token: {type: [string, 'null']}
        '400': {$ref: '#/components/responses/Problem'}
  /v1/permits/check:
    get:
      tags: [permits]
      operationId: checkPermit
      summary: Does a valid permit cover this crossing?
      description: |
        Covered only if a valid permit for the same bridge and vehicle verified the speed
        (inside its speed range), the eccentricity, the current, the column's vehicle count and,
        for columns of several vehicles, the exact spacing. Otherwise `covered: false`, the
        reasons, and the POST body that would assess the crossing. The answer is bounded
        whatever the number of stored permits: at most 16 candidate permits are examined (those
        whose indexed coverage contains the crossing) and reasons are listed for at most 5.
      parameters:
        - {name: bridge, in: query, required: true, schema: {type: string, minLength: 1}}
        - {name: vehicle, in: query, required: true, schema: {type: string, minLength: 1}}
        - {name: speed_kmh, in: query, required: true, schema: {type: number, exclusiveMinimum: 0, maximum: 120}}
        - {name: spacing_m, in: query, schema: {type: number, minimum: 0, maximum: 1000}}
        - {name: current_ms, in: query, schema: {type: number, minimum: 0, maximum: 10, default: 0}}
        - {name: eccentricity_m, in: query, schema: {type: number, minimum: -50, maximum: 50, default: 0}}
        - {name: vehicle_count, in: query, schema: {type: integer, minimum: 1, maximum: 50, default: 1}}
        - {name: condition, in: query, description: "The crossing condition; when given, only a permit issued for it (an assessment or capacity study under that condition) covers the crossing.", schema: {type: string, enum: [normal, caution, risk]}}
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: The answer.
          content:
            application/json:
              schema:
                type: object
                required: [covered, crossing]
                properties:
                  covered: {type: boolean}
                  crossing: {type: object}
                  permit: {oneOf: [{$ref: '#/components/schemas/Permit'}, {type: 'null'}]}
                  reasons: {type: array, items: {type: string}}
                  assess:
                    type: [object, 'null']
                    properties:
                      method: {type: string}
                      href: {type: string}
                      body: {$ref: '#/components/schemas/ScenarioRequest'}
        '400': {$ref: '#/components/responses/Problem'}
  /v1/permits/{id}:
    get:
      tags: [permits]
      operationId: getPermit
      summary: One permit
      parameters: [{$ref: '#/components/parameters/id'}]
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: The permit (with `Accept` preferring `text/html`, its printable page).
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Permit'}
            text/html:
              schema: {type: string}
        '404': {$ref: '#/components/responses/Problem'}
  /v1/permits/{id}/page:
    get:
      tags: [permits]
      operationId: getPermitPage
      summary: The printable permit, one A4 sheet of self-contained HTML
      description: |
        Bridge, vehicle and class, condition, speed band, spacing, current, validity, the
        permit's id and its verification data: the signing key's id and SHA-256 fingerprint,
        the public key and the signature over the document `…/document` serves. Its state
        (valid, expired, revoked, or a signature that does not verify) is printed on it. A
        permit that verifies and is not revoked carries a QR code (byte mode, error correction
        M) of the compact signed permit: `PNT1.` + canonical JSON of its fields + `.` +
        base64url of an Ed25519 signature over `pontoon-permit-compact/1`, a newline and that
        JSON, which `pontoon permits verify` accepts as well as the exported document.
      parameters: [{$ref: '#/components/parameters/id'}]
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: The page.
          content:
            text/html:
              schema: {type: string}
        '404': {$ref: '#/components/responses/Problem'}
  /v1/permits/{id}/document:
    get:
      tags: [permits]
      operationId: getPermitDocument
      summary: The signed permit document (for `pontoon permits verify`)
      description: |
        `document` is everything the permit promises; `signature` is Ed25519 (base64) over
        `pontoon-permit/1` + newline + the document as canonical JSON (keys sorted, no
        whitespace). A revoked permit carries a signed `revocation` (tag
        `pontoon-permit-revocation/1`).
      parameters: [{$ref: '#/components/parameters/id'}]
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: The signed document.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/SignedPermit'}
        '404': {$ref: '#/components/responses/Problem'}
  /v1/permits/{id}/revoke:
    post:
      tags: [permits]
      operationId: revokePermit
      summary: Revoke a permit (approver); the revocation is signed and audited
      parameters: [{$ref: '#/components/parameters/id'}]
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              additionalProperties: false
              required: [reason]
              properties:
                reason: {type: string, minLength: 1, maxLength: 500, pattern: '\S', description: 'At most 500 characters as sent, not all whitespace (stored without the whitespace around it).'}
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: The revoked permit; `check` no longer honours it.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Permit'}
        '400': {$ref: '#/components/responses/Problem'}
        '404': {$ref: '#/components/responses/Problem'}
        '409': {$ref: '#/components/responses/Problem'}
        '415': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
  /v1/permit-signing-key:
    get:
      tags: [permits]
      operationId: getPermitSigningKey
      summary: The public key this node signs with, and every key a permit may still be verified with
      description: Several nodes may each sign with their own key, and a rotated key keeps
        verifying what it signed. `keys` lists every key not revoked that is either current
        (not retired) or retired with a permit it signed still valid, newest first (at most
        100); a permit names its key in `signature.key_id`.
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: The Ed25519 public keys.
          content:
            application/json:
              schema:
                type: object
                required: [algorithm, key_id, public_key, keys]
                properties:
                  algorithm: {type: string, enum: [Ed25519]}
                  key_id: {type: string, example: 'ed25519:d2dc3091dfeffe08'}
                  public_key: {type: string, description: Base64 of the 32-byte public key.}
                  encoding: {type: string}
                  keys:
                    type: array
                    maxItems: 100
                    items:
                      type: object
                      required: [key_id, public_key, algorithm, created_at]
                      properties:
                        key_id: {type: string}
                        public_key: {type: string}
                        algorithm: {type: string, enum: [Ed25519]}
                        created_at: {type: string, format: date-time}
                        retired_at:
                          type: [string, 'null']
                          format: date-time
                          description: Set once rotated away; it signs nothing new.
  /v1/keys:
    get:
      tags: [access]
      operationId: listKeys
      summary: API keys (approver); never their tokens
      parameters:
        - {$ref: '#/components/parameters/page_size'}
        - {$ref: '#/components/parameters/page_token'}
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: A page of keys ordered by id.
          content:
            application/json:
              schema:
                type: object
                properties:
                  items: {type: array, items: {$ref: '#/components/schemas/Key'}}
                  next_page_token: {type: [string, 'null']}
        '400': {$ref: '#/components/responses/Problem'}
    post:
      tags: [access]
      operationId: createKey
      summary: Create an API key (approver); the token is in this response only
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              additionalProperties: false
              required: [name, role]
              properties:
                name: {type: string, minLength: 1, maxLength: 100, allOf: [{pattern: '^[^\u0000-\u001F\u007F-\u009F]*$'}, {pattern: '\S'}], description: 'At most 100 characters as sent, no control characters, not all whitespace.'}
                role: {type: string, enum: [viewer, planner, approver]}
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '201':
          description: Created; `token` is shown once.
          content:
            application/json:
              schema:
                allOf:
                  - {$ref: '#/components/schemas/Key'}
                  - type: object
                    required: [token]
                    properties:
                      token: {type: string, example: 'pnt_…'}
          links:
            RevokeKey: {operationId: revokeKey, parameters: {id: '$response.body#/id'}}
        '400': {$ref: '#/components/responses/Problem'}
        '415': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
  /v1/keys/{id}/revoke:
    post:
      tags: [access]
      operationId: revokeKey
      summary: Revoke an API key (approver); refused from the next request on
      parameters: [{$ref: '#/components/parameters/id'}]
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: The key, revoked.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Key'}
        '404': {$ref: '#/components/responses/Problem'}
  /v1/audit:
    get:
      tags: [access]
      operationId: listAudit
      summary: Who submitted, cancelled, issued or revoked what, and when (approver)
      parameters:
        - name: action
          in: query
          schema:
            type: string
            enum: [assessment.submit, assessment.cancel, study.submit, study.cancel,
                   permit.issue, permit.revoke, bridge.register, bridge.site, key.create, key.revoke,
                   signing_key.retire, signing_key.revoke, webhook.create, webhook.delete,
                   webhook.rotate_secret, webhook.redeliver]
        - name: actor
          in: query
          description: An API key id, `local-dev` (auth off), `cli`, `system`, or `anonymous`.
          schema: {type: string, minLength: 1}
        - name: target
          in: query
          description: The id of the assessment, permit, bridge or key acted on.
          schema: {type: string, minLength: 1}
        - {$ref: '#/components/parameters/page_size'}
        - {$ref: '#/components/parameters/page_token'}
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: A page of audit rows, newest first.
          content:
            application/json:
              schema:
                type: object
                properties:
                  items: {type: array, items: {$ref: '#/components/schemas/AuditEntry'}}
                  next_page_token: {type: [string, 'null']}
        '400': {$ref: '#/components/responses/Problem'}
  /v1/webhooks:
    get:
      tags: [webhooks]
      operationId: listWebhooks
      summary: Webhook subscriptions (approver); never their secrets
      parameters:
        - {$ref: '#/components/parameters/page_size'}
        - {$ref: '#/components/parameters/page_token'}
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: A page of subscriptions ordered by id.
          content:
            application/json:
              schema:
                type: object
                required: [items, next_page_token]
                properties:
                  items: {type: array, items: {$ref: '#/components/schemas/Webhook'}}
                  next_page_token: {type: [string, 'null']}
        '400': {$ref: '#/components/responses/Problem'}
    post:
      tags: [webhooks]
      operationId: createWebhook
      summary: Subscribe a URL to events (approver); the secret is in this response only
      description: |
        Each event of a subscribed type is delivered as a POST signed the Standard Webhooks way
        (`webhook-id`, `webhook-timestamp`, `webhook-signature`), retried with exponential
        backoff and jitter, and dead-lettered after the last attempt (docs/service.md,
        *Webhooks*). The URL must be `https://` (the receiver's certificate verified against the
        built-in roots and `PONTOON_WEBHOOK_CA_FILE`) or `http://`, its
        host on `PONTOON_WEBHOOK_ALLOWED_HOSTS` when that is set, and an address literal
        public unless its host is listed; a name's addresses are checked at each attempt. At
        most 20 subscriptions per key and 200 in all.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              type: object
              additionalProperties: false
              required: [url, event_types]
              properties:
                url: {type: string, minLength: 1, maxLength: 2048, pattern: '^http://', example: 'http://receiver.example:8080/hooks'}
                event_types:
                  type: array
                  minItems: 1
                  maxItems: 14
                  items: {$ref: '#/components/schemas/EventType'}
                description: {type: string, maxLength: 500}
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '201':
          description: Created; `secret` is shown once.
          headers:
            Location: {schema: {type: string}, description: The subscription.}
          content:
            application/json:
              schema: {$ref: '#/components/schemas/WebhookWithSecret'}
          links:
            GetWebhook: {operationId: getWebhook, parameters: {id: '$response.body#/id'}}
        '400': {$ref: '#/components/responses/Problem'}
        '415': {$ref: '#/components/responses/Problem'}
        '422': {$ref: '#/components/responses/Problem'}
  /v1/webhooks/{id}:
    get:
      tags: [webhooks]
      operationId: getWebhook
      summary: One subscription (approver)
      parameters: [{$ref: '#/components/parameters/id'}]
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: The subscription.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/Webhook'}
        '404': {$ref: '#/components/responses/Problem'}
    delete:
      tags: [webhooks]
      operationId: deleteWebhook
      summary: Delete a subscription, its deliveries and their log (approver)
      parameters: [{$ref: '#/components/parameters/id'}]
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '204': {description: Deleted.}
        '404': {$ref: '#/components/responses/Problem'}
  /v1/webhooks/{id}/rotate-secret:
    post:
      tags: [webhooks]
      operationId: rotateWebhookSecret
      summary: Replace a subscription's secret (approver); the new one is in this response only
      parameters: [{$ref: '#/components/parameters/id'}]
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: The subscription with its new secret; attempts from now on are signed with it.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/WebhookWithSecret'}
        '404': {$ref: '#/components/responses/Problem'}
  /v1/webhooks/{id}/deliveries:
    get:
      tags: [webhooks]
      operationId: listWebhookDeliveries
      summary: A subscription's delivery log, newest first, each with its attempts (approver)
      parameters:
        - {$ref: '#/components/parameters/id'}
        - {$ref: '#/components/parameters/page_size'}
        - {$ref: '#/components/parameters/page_token'}
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: A page of deliveries.
          content:
            application/json:
              schema:
                type: object
                required: [items, next_page_token]
                properties:
                  items: {type: array, items: {$ref: '#/components/schemas/WebhookDelivery'}}
                  next_page_token: {type: [string, 'null']}
        '400': {$ref: '#/components/responses/Problem'}
        '404': {$ref: '#/components/responses/Problem'}
  /v1/webhooks/{id}/deliveries/{delivery_id}/redeliver:
    post:
      tags: [webhooks]
      operationId: redeliverWebhook
      summary: Queue a delivery again now, its attempts counted afresh (approver)
      description: The same `webhook-id` as before, so a receiver that saw it already can
        tell. A delivery being attempted right now is a 409.
      parameters:
        - {$ref: '#/components/parameters/id'}
        - name: delivery_id
          in: path
          required: true
          schema: {type: string}
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '202':
          description: Queued.
          content:
            application/json:
              schema: {$ref: '#/components/schemas/WebhookDelivery'}
        '404': {$ref: '#/components/responses/Problem'}
        '409': {$ref: '#/components/responses/Problem'}
  /v1/health:
    get:
      tags: [service]
      operationId: health
      security: []
      summary: Liveness
      responses:
        '200':
          description: The process answers.
          content:
            application/json:
              schema: {type: object, properties: {status: {type: string, enum: [ok]}}}
  /v1/ready:
    get:
      tags: [service]
      operationId: ready
      security: []
      summary: Readiness (database reachable, migrations applied, workers alive) and this node's role
      responses:
        '200':
          description: Ready; `checks.workers` shows the pool's counters.
          content:
            application/json:
              schema:
                type: object
                properties:
                  status: {type: string, enum: [ready]}
                  role: {$ref: '#/components/schemas/NodeRole'}
                  node:
                    type: object
                    properties:
                      id: {type: string}
                      role: {$ref: '#/components/schemas/NodeRole'}
                      build: {type: string, description: The solver build id (crate version and a hash of the executable).}
                      started_at: {type: string, format: date-time}
                  checks: {type: object}
        '503': {$ref: '#/components/responses/Problem'}
  /v1/nodes:
    get:
      tags: [service]
      operationId: listNodes
      summary: The live nodes on this service's database (approver)
      description: Every node (`pontoon serve`, `serve --workers 0`, `pontoon worker`) that is not
        stopped and heartbeated within one lease (`live_within_s`), oldest first, at most 500,
        with its build, workers and the units its workers hold leases on.
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: The live nodes.
          content:
            application/json:
              schema:
                type: object
                required: [items, live_within_s]
                properties:
                  live_within_s: {type: number}
                  items:
                    type: array
                    maxItems: 500
                    items:
                      type: object
                      required: [id, role, build, workers, holding]
                      properties:
                        id: {type: string}
                        role: {$ref: '#/components/schemas/NodeRole'}
                        build: {type: string}
                        hostname: {type: string}
                        pid: {type: integer}
                        addr: {type: [string, 'null'], description: 'Where an API node listens.'}
                        workers: {type: integer}
                        signing_key_id: {type: [string, 'null']}
                        started_at: {type: string, format: date-time}
                        heartbeat_at: {type: string, format: date-time}
                        this_node: {type: boolean, description: The node that answered.}
                        holding:
                          type: array
                          items:
                            type: object
                            properties:
                              kind: {type: string, enum: [assessment, line]}
                              id: {type: string, description: 'The assessment id, or the line''s study id.'}
                              line_index: {type: [integer, 'null']}
                              lease_owner: {type: string}
                              lease_expires_at: {type: string, format: date-time}
                              attempts: {type: integer}
  /v1/openapi.json:
    get:
      tags: [service]
      operationId: openapi
      summary: This document as JSON
      responses:
        '401': {$ref: '#/components/responses/Unauthenticated'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/RateLimited'}
        '200':
          description: The OpenAPI document.
          content:
            application/json:
              schema: {type: object}
components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
      description: An API key (`pnt_…`) from `pontoon keys create`, `POST /v1/keys`, or the one
        printed on a first start with no keys.
  parameters:
    id:
      name: id
      in: path
      required: true
      schema: {type: string}
    page_size:
      name: page_size
      in: query
      schema: {type: integer, minimum: 1, maximum: 100, default: 20}
    page_token:
      name: page_token
      in: query
      description: Opaque token from `next_page_token` (base64url); valid only with the same filters, and any other token is a 400.
      schema: {type: string, minLength: 1, maxLength: 4096, pattern: '^[A-Za-z0-9_-]+$'}
  responses:
    Unauthenticated:
      description: No API key, or an unknown or revoked one.
      headers:
        WWW-Authenticate: {schema: {type: string}, description: 'Bearer realm="pontoon"'}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    Forbidden:
      description: The key's role does not allow this route (or this job is another key's).
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    RateLimitedOrKeyQueueFull:
      description: The key's rate limit is used up, or the key holds as many crossings
        queued or running as one key may (PONTOON_MAX_QUEUED_CROSSINGS_PER_KEY).
      headers:
        Retry-After: {schema: {type: integer}, description: Seconds before retrying.}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    RateLimited:
      description: The key's rate limit is used up.
      headers:
        Retry-After: {schema: {type: integer}, description: Seconds until a request is allowed.}
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
    Problem:
      description: An RFC 9457 problem naming the field at fault.
      content:
        application/problem+json:
          schema: {$ref: '#/components/schemas/Problem'}
  schemas:
    EventType:
      type: string
      description: An event of the log (docs/service.md, *Events*); a webhook's body is
        `{"type", "timestamp", "data"}`.
      enum: [assessment.queued, assessment.running, assessment.progress, assessment.succeeded,
             assessment.failed, assessment.cancelled, capacity_study.queued,
             capacity_study.running, capacity_study.progress, capacity_study.succeeded,
             capacity_study.failed, capacity_study.cancelled, permit.issued, permit.revoked]
    Webhook:
      type: object
      required: [id, url, event_types, description, created_at, created_by, updated_at, links]
      properties:
        id: {type: string, example: wh_5f0c…}
        url: {type: string}
        event_types: {type: array, items: {$ref: '#/components/schemas/EventType'}}
        description: {type: [string, 'null']}
        created_at: {type: string, format: date-time}
        created_by: {type: string, description: The API key that created it.}
        updated_at: {type: string, format: date-time}
        links:
          type: object
          properties:
            self: {type: string}
            deliveries: {type: string}
            rotate_secret: {type: string}
    WebhookWithSecret:
      allOf:
        - {$ref: '#/components/schemas/Webhook'}
        - type: object
          required: [secret]
          properties:
            secret: {type: string, pattern: '^whsec_[A-Za-z0-9+/]+=*$', description: '`whsec_` + base64 of 32 random bytes: the HMAC-SHA256 key of every signature. Shown once.'}
    WebhookAttempt:
      type: object
      required: [attempt, at, duration_ms, http_status, error]
      properties:
        attempt: {type: integer, minimum: 1, description: 'The attempt''s number since the delivery was (re)queued.'}
        at: {type: string, format: date-time}
        duration_ms: {type: integer, minimum: 0}
        http_status: {type: [integer, 'null'], description: 'The receiver''s status; null when it did not answer (refused address, connection, timeout).'}
        error: {type: [string, 'null'], description: 'Why the attempt failed (a 3xx: redirects are not followed); null for a 2xx.'}
    WebhookDelivery:
      type: object
      required: [id, webhook_id, event_seq, event_type, status, attempt_count, next_attempt_at, created_at, finished_at, attempts, links]
      properties:
        id: {type: string, description: 'The `webhook-id` header of every attempt.', example: msg_42_wh_5f0c…}
        webhook_id: {type: string}
        event_seq: {type: integer}
        event_type: {$ref: '#/components/schemas/EventType'}
        status: {type: string, enum: [queued, running, succeeded, failed], description: '`failed`: the dead letter after the last attempt.'}
        attempt_count: {type: integer, minimum: 0}
        next_attempt_at: {type: [string, 'null'], format: date-time}
        created_at: {type: string, format: date-time}
        finished_at: {type: [string, 'null'], format: date-time}
        attempts: {type: array, maxItems: 20, items: {$ref: '#/components/schemas/WebhookAttempt'}}
        links:
          type: object
          properties:
            redeliver: {type: string}
    NodeRole:
      type: string
      enum: [api+workers, api, worker]
      description: '`pontoon serve` (the API and workers), `serve --workers 0` (the API only),
        `pontoon worker` (workers only).'
    Problem:
      type: object
      required: [type, title, status, detail]
      properties:
        type: {type: string, example: 'urn:pontoon:problem:validation'}
        title: {type: string}
        status: {type: integer}
        detail: {type: string}
        instance: {type: string}
        request_id: {type: string}
        errors:
          type: array
          items:
            type: object
            required: [field, message]
            properties:
              field: {type: string, example: speed_kmh}
              message: {type: string, example: 'must be >= 1 and <= 120, got 300'}
    ScenarioRequest:
      type: object
      description: The crossing request (see docs/scenario.md for every field and its range). An unknown field is a 422, here and in every object below.
      required: [bridge, vehicles]
      additionalProperties: false
      properties:
        bridge:
          oneOf:
            - {type: string, description: Preset name or registered bridge id.}
            - {$ref: '#/components/schemas/BridgeSpec'}
        vehicles:
          type: array
          description: In driving order. Each is a model (force, sprung, rigid), a mass-only description, or {vehicle_class} (e.g. MLC70T, or {mlc, kind}). At least one (none only for a static current-only study); at most 100 vehicles and 500 axles in the whole column (vehicles × convoy.count).
          maxItems: 20
          items: {$ref: '#/components/schemas/VehicleSpec'}
        condition: {type: string, enum: [normal, caution, risk], description: "Crossing condition; fills and checks speed, spacing and lateral placement."}
        convoy:
          type: object
          additionalProperties: false
          properties:
            count: {type: integer, minimum: 1, maximum: 50}
            spacing_m: {type: number, minimum: 0, maximum: 1000}
        speed_kmh:
          type: number
          minimum: 1
          maximum: 120
          description: Required in dynamic mode unless a condition fills it; unused in static
            mode, but held to this range there too when given.
        eccentricity_m: {type: number, description: Within half the deck width.}
        mode: {type: string, enum: [dynamic, static]}
        vehicle_positions_m: {type: array, minItems: 1, maxItems: 1000, items: {type: number, minimum: 0}, description: 'Static mode: positions of the leading axle, each from 0 to the bridge length plus the column''s leading-to-last-axle length (an axle on the bridge).'}
        analysis:
          type: object
          additionalProperties: false
          description: The job's cost (cases × time steps × DOFs) is also bounded as a whole; see the operation's description.
          properties:
            element_length_m: {type: number, minimum: 0.01, maximum: 10, default: 0.5, description: 'Must divide the pontoon length; 4 to 20,000 elements.'}
            time_step_s: {type: number, minimum: 0.00001, maximum: 0.1}
            tail_s: {type: number, minimum: 0, maximum: 600, default: 2}
            added_mass_coefficient: {type: number, minimum: 0, maximum: 10}
            added_inertia_coefficient: {type: number, minimum: 0, maximum: 10}
            damping_ratio: {type: number, minimum: 0, maximum: 0.5}
            buoyancy: {type: string, enum: [lift-off, linear], default: lift-off, description: '"linear" (the thesis water) never yields a permit.'}
            added_mass_when_dry: {type: string, enum: [removed, kept], default: removed, description: 'The added mass of hull out of the water. "kept" (the thesis model, excluded by evidence: docs/scenario.md, Water contact) is for comparison and never yields a permit.'}
            wheel_contact: {type: string, enum: [unilateral, bilateral], default: unilateral, description: '"bilateral" (the thesis tyre that never leaves the deck) is for comparison and never yields a permit.'}
            tyre: {type: string, enum: [compliant, rigid], default: compliant, description: '"compliant": a tyre spring (25 mm static deflection, 5 % damping) between each axle''s unsprung mass and the deck. "rigid" (the thesis tyre) is for comparison and never yields a permit.'}
        uncertainty: {$ref: '#/components/schemas/Uncertainty'}
        limits: {type: object, additionalProperties: false, properties: {freeboard_fraction: {type: number, exclusiveMinimum: 0, maximum: 1}}}
        current:
          type: object
          required: [velocity_ms]
          additionalProperties: false
          properties:
            velocity_ms: {type: number, exclusiveMinimum: 0, maximum: 5}
            profile: {type: string, enum: [turbulent, laminar, uniform], default: turbulent}
            channel_width_m: {type: number, minimum: 1, maximum: 10000}
            drag_coefficient: {type: number, minimum: 0, maximum: 5, default: 1.0}
            friction_coefficient: {type: number, minimum: 0, maximum: 0.1, description: Default from the ITTC-57 line.}
        boats:
          type: array
          maxItems: 20
          items:
            type: object
            required: [position_m]
            additionalProperties: false
            properties:
              position_m: {type: number}
              force_kn: {type: number, minimum: 0, maximum: 1000}
        optimise_boat_forces: {type: boolean, default: false}
        verify_envelope: {type: boolean, default: true}
    Range:
      type: object
      required: [min, max]
      additionalProperties: false
      properties:
        min: {type: number}
        max: {type: number}
    Uncertainty:
      type: object
      additionalProperties: false
      description: 'The inputs nobody measures, as ranges the verdict must hold across (docs/scenario.md, Uncertain inputs). Each range must contain the nominal value and lie within its bounds; unset ranges take the bridge''s own, then the defaults. A request that narrows or widens them gets a permit that records the box.'
      properties:
        added_mass_coefficient: {allOf: [{$ref: '#/components/schemas/Range'}], description: 'Heave added-mass coefficient (roll in proportion). Default 1.0–1.4; bounds 0.5–2.0.'}
        damping_ratio: {allOf: [{$ref: '#/components/schemas/Range'}], description: 'Default 0.03–0.07; bounds 0.005–0.2.'}
        water_density_kg_m3: {allOf: [{$ref: '#/components/schemas/Range'}], description: 'Default 1000–1025; bounds 990–1050.'}
        bridge_mass_scale: {allOf: [{$ref: '#/components/schemas/Range'}], description: 'Factor on the bridge''s mass per length. Default 0.95–1.05; bounds 0.8–1.2.'}
        drag_coefficient: {allOf: [{$ref: '#/components/schemas/Range'}], description: 'With a current only. Default 0.5–1.2; bounds 0.3–2.0.'}
        vehicle_mass_scale: {allOf: [{$ref: '#/components/schemas/Range'}], description: 'Factor on every vehicle''s masses and axle loads. Default 0.9–1.0; bounds 0.7–1.0 for a catalogued class (its vehicle is the upper bound), 0.7–1.2 for a stated mass.'}
        nominal_only: {type: boolean, default: false, description: 'Solve the nominal inputs only: no robust verdict, never a permit.'}
    VehicleSpec:
      type: object
      additionalProperties: false
      description: 'One of: a catalogue class (vehicle_class, with at most name, mass_t to scale it, body_frequency_hz, suspension_damping_ratio and width_m beside it); model "force" (mass_t); model "sprung" (sprung_mass_t, unsprung_mass_t, stiffness_kn_m, damping_kns_m); model "rigid" (body_mass_t, pitch_inertia_tm2, axles); or no model (mass_t, axle_count, axle_spacing_m, body_frequency_hz, suspension_damping_ratio). A field the chosen form does not use is a 422.'
      properties:
        vehicle_class:
          oneOf:
            - {type: string, pattern: '^[\s_-]*[mM][\s_-]*[lL][\s_-]*[cC][\s_-]*(?:4|8|1[\s_-]*2|1[\s_-]*6|2[\s_-]*0|2[\s_-]*4|3[\s_-]*0|4[\s_-]*0|5[\s_-]*0|6[\s_-]*0|7[\s_-]*0|8[\s_-]*0|9[\s_-]*0|1[\s_-]*0[\s_-]*0|1[\s_-]*2[\s_-]*0|1[\s_-]*5[\s_-]*0)[\s_-]*[tTwW][\s_-]*$', description: 'A catalogue id, e.g. MLC70T (GET /v1/vehicle-classes; case, spaces, - and _ are ignored).'}
            - type: object
              required: [mlc, kind]
              additionalProperties: false
              properties:
                mlc: {type: integer, minimum: 0}
                kind: {type: string, enum: [tracked, wheeled]}
        width_m: {type: number, exclusiveMinimum: 0, maximum: 20}
        model: {type: string, enum: [force, sprung, rigid, generic]}
        name: {type: string}
        mass_t: {type: number, exclusiveMinimum: 0, maximum: 1000}
        sprung_mass_t: {type: number, exclusiveMinimum: 0, maximum: 1000}
        unsprung_mass_t: {type: number, minimum: 0, maximum: 1000}
        stiffness_kn_m: {type: number, exclusiveMinimum: 0, maximum: 10000000}
        damping_kns_m: {type: number, minimum: 0, maximum: 1000000}
        body_mass_t: {type: number, exclusiveMinimum: 0, maximum: 1000}
        pitch_inertia_tm2: {type: number, exclusiveMinimum: 0, maximum: 1000000}
        axles:
          type: array
          minItems: 1
          maxItems: 20
          items:
            type: object
            required: [offset_m, stiffness_kn_m]
            additionalProperties: false
            properties:
              offset_m: {type: number, minimum: -50, maximum: 50, description: "From the centre of mass, positive forward."}
              unsprung_mass_t: {type: number, minimum: 0, maximum: 1000, default: 0}
              stiffness_kn_m: {type: number, exclusiveMinimum: 0, maximum: 10000000}
              damping_kns_m: {type: number, minimum: 0, maximum: 1000000, default: 0}
        axle_count: {type: integer, minimum: 1, maximum: 20}
        axle_spacing_m: {type: number, minimum: 0.1, maximum: 30}
        body_frequency_hz: {type: number, minimum: 0.2, maximum: 20}
        suspension_damping_ratio: {type: number, minimum: 0, maximum: 2}
    BridgeSpec:
      type: object
      required: [width_m, depth_m, section, material]
      additionalProperties: false
      description: 'Pontoons (pontoon_count with pontoon_length_m) or a plain beam (length_m), not both; hinge_every or hinge_positions_m, not both. The physical ranges and their reasons are in docs/scenario.md (Ranges); g_pa must also lie within 1/100 and 1/2 of e_pa.'
      oneOf:
        - required: [length_m]
          not: {anyOf: [{required: [pontoon_count]}, {required: [pontoon_length_m]}]}
        - required: [pontoon_count, pontoon_length_m]
          not: {required: [length_m]}
      not: {required: [hinge_every, hinge_positions_m]}
      properties:
        name: {type: string}
        pontoon_count: {type: integer, minimum: 1, maximum: 500, description: With pontoon_length_m; or length_m alone for a plain beam.}
        pontoon_length_m: {type: number, minimum: 0.5, maximum: 200}
        length_m: {type: number, minimum: 1, maximum: 5000, description: A plain beam of this length (instead of pontoons).}
        hinge_every: {type: integer, minimum: 1, description: 'Hinges between bays of this many pontoons (at most pontoon_count); not with hinge_positions_m.'}
        hinge_positions_m: {type: array, items: {type: number, exclusiveMinimum: 0}, description: Inside the bridge (below its length).}
        width_m: {type: number, minimum: 0.1, maximum: 100}
        depth_m: {type: number, minimum: 0.05, maximum: 50}
        section:
          type: object
          required: [area_m2, iz_m4, iy_m4, j_m4]
          additionalProperties: false
          properties:
            area_m2: {type: number, minimum: 0.0001, maximum: 10}
            iz_m4: {type: number, minimum: 0.000001, maximum: 1000, description: Vertical bending (about z).}
            iy_m4: {type: number, minimum: 0.000001, maximum: 1000, description: Lateral bending (about y).}
            j_m4: {type: number, minimum: 0.000001, maximum: 1000}
        material:
          oneOf:
            - {type: string, enum: [steel, aluminium, aluminum]}
            - type: object
              required: [e_pa, g_pa, density_kg_m3]
              additionalProperties: false
              properties:
                e_pa: {type: number, minimum: 100000000, maximum: 1000000000000}
                g_pa: {type: number, minimum: 1000000, maximum: 500000000000, description: 'At least e_pa / 100 and at most e_pa / 2.'}
                density_kg_m3: {type: number, minimum: 100, maximum: 25000}
        mass_per_length_kg_m: {type: number, minimum: 1, maximum: 100000, description: 'Default density × area (which must lie in the same range).'}
        roadway_width_m: {type: number, exclusiveMinimum: 0, description: Width vehicles may use (at most the deck width; default the deck width; presets 4.09 m).}
        uncertainty: {allOf: [{$ref: '#/components/schemas/Uncertainty'}], description: "This bridge's own ranges (a request's take precedence)."}
        water:
          description: '"none": no buoyancy and no added mass (non-floating verification models).'
          oneOf:
            - {type: string, enum: [none]}
            - type: object
              additionalProperties: false
              properties:
                density_kg_m3: {type: number, minimum: 500, maximum: 1500, default: 1000}
    VehicleClass:
      type: object
      description: A STANAG 2021 hypothetical vehicle resolved into the solver's rigid-body model (docs/vehicles.md).
      properties:
        id: {type: string, examples: [MLC70T]}
        label: {type: string}
        mlc: {type: integer}
        kind: {type: string, enum: [tracked, wheeled]}
        mass_t: {type: number}
        axle_loads_t: {type: array, items: {type: number}}
        axle_spacings_m: {type: array, items: {type: number}}
        wheelbase_m: {type: number}
        track_contact_length_m: {type: number}
        overall_width_m: {type: number}
        pitch_inertia_tm2: {type: number}
        interpolated: {type: array, items: {type: string}}
      additionalProperties: true
    Bridge:
      type: object
      required: [id]
      properties:
        id: {type: string}
        source: {type: string, enum: [preset, registered]}
        read_only: {type: boolean}
        bridge: {$ref: '#/components/schemas/BridgeSpec'}
        resolved: {type: object, description: The bridge in SI as the solver sees it.}
        created_at: {type: [string, 'null'], format: date-time}
        site:
          description: Where a registered bridge stands (null for presets and bridges without one).
          oneOf:
            - {$ref: '#/components/schemas/BridgeSite'}
            - {type: 'null'}
    BridgeSiteSpec:
      type: object
      additionalProperties: false
      required: [latitude_deg, longitude_deg]
      properties:
        latitude_deg: {type: number, minimum: -90, maximum: 90, description: 'WGS 84, degrees north.'}
        longitude_deg: {type: number, minimum: -180, maximum: 180, description: 'WGS 84, degrees east.'}
        river: {type: [string, 'null'], maxLength: 100, pattern: '^[^\x00-\x1f\x7f-\x9f]*$', description: 'At most 100 characters, no control characters.'}
        gap_width_m: {type: [number, 'null'], exclusiveMinimum: 0, maximum: 10000, description: 'The gap the bridge spans [m].'}
        label: {type: [string, 'null'], maxLength: 200, pattern: '^[^\x00-\x1f\x7f-\x9f]*$', description: 'Free text, at most 200 characters, no control characters.'}
    BridgeSite:
      type: object
      properties:
        latitude_deg: {type: number}
        longitude_deg: {type: number}
        river: {type: [string, 'null']}
        gap_width_m: {type: [number, 'null']}
        label: {type: [string, 'null']}
        updated_at: {type: string, format: date-time}
    BridgeFeatureCollection:
      type: object
      required: [type, features]
      properties:
        type: {type: string, enum: [FeatureCollection]}
        next_page_token: {type: [string, 'null']}
        features:
          type: array
          items:
            type: object
            required: [type, id, geometry, properties]
            properties:
              type: {type: string, enum: [Feature]}
              id: {type: string}
              geometry:
                type: object
                required: [type, coordinates]
                properties:
                  type: {type: string, enum: [Point]}
                  coordinates:
                    type: array
                    description: '[longitude_deg, latitude_deg] (RFC 7946).'
                    minItems: 2
                    maxItems: 2
                    items: {type: number}
              properties:
                type: object
                properties:
                  id: {type: string}
                  name: {type: [string, 'null']}
                  river: {type: [string, 'null']}
                  gap_width_m: {type: [number, 'null']}
                  label: {type: [string, 'null']}
                  card:
                    description: The current card (latest succeeded capacity study), or null.
                    oneOf:
                      - type: object
                        properties:
                          study_id: {type: string}
                          finished_at: {type: [string, 'null'], format: date-time}
                          rows: {type: array, items: {$ref: '#/components/schemas/CardEntry'}}
                      - {type: 'null'}
                  links: {type: object, additionalProperties: {type: string}}
    CardHeaviest:
      type: object
      additionalProperties: false
      properties:
        vehicle_class: {type: string}
        mlc: {type: integer}
        max_speed_kmh: {type: number}
    SignedCard:
      type: object
      additionalProperties: false
      required: [format, algorithm, key_id, document, signature]
      properties:
        format: {type: string, enum: [pontoon-card/1]}
        algorithm: {type: string, enum: [Ed25519]}
        key_id: {type: string}
        signature: {type: string, description: 'Ed25519 over pontoon-card/1, a newline and the canonical document, base64.'}
        document:
          type: object
          additionalProperties: false
          properties:
            format: {type: string, enum: [pontoon-card/1]}
            bridge:
              type: object
              properties:
                id: {type: string}
                hash: {type: [string, 'null']}
            study_id: {type: string}
            issued_at: {type: string, format: date-time}
            valid_until: {type: string, format: date-time}
            key_id: {type: string}
            card:
              type: array
              items:
                type: object
                additionalProperties: false
                properties:
                  condition: {type: string}
                  current_ms: {type: number}
                  heaviest_tracked:
                    oneOf: [{$ref: '#/components/schemas/CardHeaviest'}, {type: 'null'}]
                  heaviest_wheeled:
                    oneOf: [{$ref: '#/components/schemas/CardHeaviest'}, {type: 'null'}]
            classes:
              type: array
              items:
                type: object
                additionalProperties: false
                properties:
                  vehicle_class: {type: string}
                  kind: {type: string, enum: [tracked, wheeled]}
                  mlc: {type: integer}
                  condition: {type: string}
                  current_ms: {type: number}
                  permitted: {type: boolean}
                  max_speed_kmh: {type: [number, 'null']}
                  utilisation: {type: [number, 'null']}
                  freeboard_limit: {type: [number, 'null']}
    Vehicle:
      type: object
      properties:
        id: {type: string, description: Hash of the resolved vehicles' physics (veh-…).}
        label: {type: string}
        class: {type: [string, 'null']}
    CaseSummary:
      type: object
      properties:
        index: {type: integer}
        label: {type: string}
        speed_kmh: {type: [number, 'null']}
        eccentricity_m: {type: number}
        convoy_count: {type: integer}
        with_current: {type: boolean}
        verdict: {type: string, enum: [GO, NO-GO]}
        freeboard_utilisation: {type: number}
        max_deflection_m: {type: number}
        daf_deflection: {type: [number, 'null']}
        daf_moment: {type: [number, 'null']}
        max_moment_knm: {type: number}
        mirror_of:
          type: integer
          description: Present when this case was not solved on its own. Its outcome is the
            mirror image of the case with this `index` (the same crossing at the opposite
            eccentricity in still water, which the solver reproduces exactly).
    Summary:
      type: object
      description: The governing (worst) case's numbers, the governing case, every case solved
        (bounding and refined), and the permit or why there is none. `pontoon assess` prints the
        same fields over the governing case's full result.
      properties:
        verdict: {type: string, enum: [GO, NO-GO], description: 'The final verdict: the robust one where the box was searched (robust.verdict), else the nominal one.'}
        verdict_reason: {type: string}
        nominal_verdict: {type: string, enum: [GO, NO-GO], description: The verdict at the nominal inputs (the governing case's).}
        robust: {$ref: '#/components/schemas/Robust'}
        condition: {type: string, enum: [normal, caution, risk], description: The crossing condition the request named.}
        condition_applied:
          type: object
          description: What the condition set and why (rules, speed and spacing used, eccentricities assessed, values filled in, warnings).
        freeboard_utilisation: {type: number}
        freeboard_limit: {type: number}
        freeboard_margin: {type: number}
        max_deflection_m: {type: number}
        max_edge_deflection_m: {type: number}
        static_max_deflection_m: {type: number}
        daf_deflection: {type: [number, 'null']}
        max_moment_knm: {type: number}
        static_max_moment_knm: {type: number}
        daf_moment: {type: [number, 'null']}
        governing_position_m: {type: number}
        governing_time_s: {type: [number, 'null']}
        warnings: {type: array, items: {type: string}, description: "The condition's warnings first, then the governing case's, then the other bounding cases'."}
        governing_case: {$ref: '#/components/schemas/CaseSummary'}
        cases: {type: array, items: {$ref: '#/components/schemas/CaseSummary'}, description: "The bounding cases (case_count of them), in plan order."}
        refined_cases:
          type: array
          items: {$ref: '#/components/schemas/CaseSummary'}
          description: Speeds solved between grid points around local maxima of the utilisation (docs/service.md); indices continue after the bounding cases.
        refinement:
          type: object
          properties:
            tolerance_kmh: {type: number, description: "The widest interval either side of a refined peak speed when its search stopped: the reported speed is within this of the true maximiser."}
            solves: {type: integer}
            max_solves: {type: integer, description: The bound known before solving.}
        permit_id: {type: [string, 'null']}
        no_permit_reason: {type: [string, 'null']}
    PointResult:
      type: object
      properties:
        inputs:
          type: array
          description: The inputs off their nominal value (empty at the nominal point).
          items: {type: object, properties: {input: {type: string}, value: {type: number}}}
        case: {type: string}
        speed_kmh: {type: [number, 'null']}
        verdict: {type: string, enum: [GO, NO-GO]}
        freeboard_utilisation: {type: number}
    Robust:
      type: object
      description: The robust verdict over the uncertain inputs' box (docs/service.md, Robust verdicts).
      properties:
        verdict: {type: string, enum: [GO, NO-GO (not robust), NO-GO]}
        freeboard_utilisation: {type: number, description: 'The worst point''s utilisation, or the screen''s bound for a screened crossing.'}
        nominal_utilisation: {type: number}
        freeboard_limit: {type: number}
        screened: {type: boolean}
        screen_bound: {type: [number, 'null']}
        box:
          type: array
          items:
            type: object
            properties:
              input: {type: string}
              min: {type: number}
              nominal: {type: number}
              max: {type: number}
              from: {type: string, enum: [default, bridge, request]}
        worst: {$ref: '#/components/schemas/PointResult'}
        tornado:
          type: array
          description: One bar per varying input, largest swing first; each end the governing case at that input's range end, the others nominal, at the speed moved with the first vertical frequency.
          items:
            type: object
            properties:
              input: {type: string}
              nominal: {type: number}
              low: {type: [object, 'null']}
              high: {type: [object, 'null']}
              swing: {type: number}
        search:
          type: [object, 'null']
          properties:
            corners: {type: array, items: {$ref: '#/components/schemas/PointResult'}}
            rounds: {type: integer}
            converged: {type: boolean}
            interaction: {type: number}
            miss_bound: {type: number}
        solves: {type: integer}
        reason: {type: string}
    Assessment:
      type: object
      required: [id]
      properties:
        id: {type: string}
        status: {type: string, enum: [queued, running, succeeded, failed, cancelled]}
        progress: {type: number, minimum: 0, maximum: 1}
        attempts: {type: integer}
        cancel_requested: {type: boolean}
        created_at: {type: string, format: date-time}
        started_at: {type: [string, 'null'], format: date-time}
        finished_at: {type: [string, 'null'], format: date-time}
        updated_at: {type: string, format: date-time}
        bridge: {type: string}
        vehicle: {$ref: '#/components/schemas/Vehicle'}
        speed_kmh: {type: [number, 'null']}
        eccentricity_m: {type: number}
        convoy_count: {type: integer}
        spacing_m: {type: number}
        current_ms: {type: number}
        verify_envelope: {type: boolean}
        case_count: {type: integer, description: "The bounding cases; refinement between grid speeds adds summary.refinement.solves more (at most refinement.max_solves)."}
        submitted_by: {type: [string, 'null'], description: The API key id that submitted it (its owner).}
        request: {$ref: '#/components/schemas/ScenarioRequest'}
        error: {type: [string, 'null']}
        summary: {oneOf: [{$ref: '#/components/schemas/Summary'}, {type: 'null'}]}
        report_href: {type: [string, 'null'], description: The HTML report (once succeeded).}
        links: {type: object}
    Outcome:
      type: object
      description: The solver's result contract (src/fem/result.rs) plus `assessment_id` and `case`.
      properties:
        verdict: {type: string, enum: [GO, NO-GO]}
        freeboard_utilisation: {type: number}
        freeboard_limit: {type: number}
        max_deflection_m: {type: number}
        daf_deflection: {type: [number, 'null']}
        daf_moment: {type: [number, 'null']}
        max_moment_knm: {type: number}
        envelope: {type: object}
        histories: {type: object}
        added_mass_when_dry:
          type: object
          description: How the added mass of hull out of the water was treated (docs/scenario.md, Water contact).
          properties:
            used: {type: string, enum: [removed, kept]}
            pinned: {type: boolean}
            hull_dry: {type: boolean}
            mass_changes: {type: integer}
        max_hull_rise_m: {type: number, description: "The hull's largest rise above the still waterline (0 where it never left the water)."}
        hull_lifted_out: {$ref: '#/components/schemas/WaterState'}
        deck_submerged: {$ref: '#/components/schemas/WaterState'}
        axle_separations:
          type: array
          description: Every flight of an axle off the deck (docs/scenario.md, Wheels that leave the deck); at most 200, then axle_separations_truncated.
          items: {$ref: '#/components/schemas/AxleSeparation'}
        axle_separations_truncated: {type: boolean}
        assessment_id: {type: string}
        case:
          type: object
          properties:
            index: {type: integer}
            label: {type: string}
            governing: {type: boolean}
    AxleSeparation:
      type: object
      description: One flight of an axle's unsprung mass off the deck.
      properties:
        vehicle: {type: integer, description: Index of the vehicle in the column (convoy copies counted).}
        axle: {type: integer, description: Index of the axle in its vehicle.}
        position_m: {type: number, description: "Where the axle lifted off, from the bridge's start."}
        start_s: {type: number}
        duration_s: {type: number}
        distance_m: {type: [number, 'null'], description: Distance travelled in the air.}
        max_gap_m: {type: number, description: "The tyre's bottom above the deck."}
        landing_speed_ms: {type: [number, 'null']}
        landing_impulse_ns: {type: [number, 'null'], description: A rigid tyre's landing only.}
        landing_force_kn: {type: [number, 'null'], description: "A compliant tyre's landing: the largest contact force within 0.2 s of touching down."}
        static_load_kn: {type: number}
    WaterState:
      type: object
      description: A one-sided water state reached during the crossing.
      properties:
        max_m: {type: number}
        position_m: {type: number}
        time_s: {type: [number, 'null']}
        from_m: {type: number}
        to_m: {type: number}
        outside_validity: {type: boolean}
    Permit:
      type: object
      properties:
        id: {type: string}
        bridge: {type: string}
        vehicle: {$ref: '#/components/schemas/Vehicle'}
        min_speed_kmh: {type: number}
        max_speed_kmh: {type: number}
        speed_grid_kmh: {type: [number, 'null']}
        min_spacing_m: {type: number, description: Equal to spacing_m; see spacing_rule.}
        spacing_rule: {type: string}
        spacing_m: {type: number, description: The only spacing covered for columns of several vehicles.}
        max_vehicles: {type: integer}
        vehicle_counts: {type: array, items: {type: integer}}
        min_eccentricity_m: {type: number}
        max_eccentricity_m: {type: number}
        min_current_ms: {type: number}
        max_current_ms: {type: number}
        freeboard_utilisation: {type: number}
        freeboard_limit: {type: number}
        robust:
          type: [object, 'null']
          description: "The robust verdict the permit rests on (signed with it): the box of uncertain inputs it was verified over and the robust utilisation. null on a permit issued before robust verdicts, which check refuses."
          properties:
            freeboard_utilisation: {type: number}
            nominal_utilisation: {type: number}
            screened: {type: boolean}
            box: {type: array, items: {type: object}}
        assessment_id: {type: string}
        issued_at: {type: string, format: date-time}
        valid_until: {type: string, format: date-time}
        valid_now: {type: boolean, description: "Issued, not expired and not revoked."}
        revoked_at: {type: [string, 'null'], format: date-time}
        revocation_reason: {type: [string, 'null']}
        solver_version: {type: [string, 'null']}
        signature:
          type: object
          description: Whether the stored permit still matches its signature; `check` honours
            only permits whose signature is valid.
          properties:
            key_id: {type: [string, 'null']}
            valid: {type: boolean}
            problem: {type: string}
    SignedPermit:
      type: object
      required: [format, algorithm, document, signature]
      properties:
        format: {type: string, enum: [pontoon-permit/1]}
        algorithm: {type: string, enum: [Ed25519]}
        key_id: {type: [string, 'null']}
        document:
          type: object
          description: Bridge id and hash, vehicle identity, condition, speed, spacing,
            eccentricity and current bands, coverage, validity, assessment id, solver version.
        signature: {type: [string, 'null'], description: Base64 Ed25519 signature.}
        revocation:
          oneOf:
            - type: 'null'
            - type: object
              properties:
                document: {type: object}
                signature: {type: [string, 'null']}
    Key:
      type: object
      required: [id]
      properties:
        id: {type: string, example: key-3f9a1c0d2b7e}
        name: {type: string}
        role: {type: string, enum: [viewer, planner, approver]}
        created_at: {type: string, format: date-time}
        created_by: {type: [string, 'null']}
        revoked_at: {type: [string, 'null'], format: date-time}
        revoked_by: {type: [string, 'null']}
        links: {type: object}
    AuditEntry:
      type: object
      properties:
        seq: {type: integer}
        at: {type: string, format: date-time}
        actor: {type: string, description: 'An API key id, `local-dev` (auth off), `cli`, `system`, or `anonymous` (a record with no owning key).'}
        action: {type: string}
        target:
          type: object
          properties:
            kind: {type: string, enum: [assessment, study, permit, bridge, key, signing_key, webhook, webhook_delivery]}
            id: {type: string}
        detail: {type: [string, 'null']}
    ColumnResult:
      type: object
      properties:
        spacing_m: {type: number, description: Clear gap between the vehicles.}
        vehicles: {type: integer, description: Vehicles in the column assessed (the bridge full of it).}
        max_speed_kmh: {type: [number, 'null'], description: 'Highest grid speed such that it and every lower one are GO for the column.'}
        utilisation: {type: [number, 'null']}
        vehicles_per_hour: {type: [number, 'null']}
        nogo_speed_kmh: {type: [number, 'null']}
        reason: {type: string}
    StudyRequest:
      type: object
      required: [bridge]
      additionalProperties: false
      properties:
        bridge: {description: 'A preset name, a registered bridge id, or an inline bridge.'}
        vehicle_classes: {type: array, items: {type: string, pattern: '^[\s_-]*[mM][\s_-]*[lL][\s_-]*[cC][\s_-]*(?:4|8|1[\s_-]*2|1[\s_-]*6|2[\s_-]*0|2[\s_-]*4|3[\s_-]*0|4[\s_-]*0|5[\s_-]*0|6[\s_-]*0|7[\s_-]*0|8[\s_-]*0|9[\s_-]*0|1[\s_-]*0[\s_-]*0|1[\s_-]*2[\s_-]*0|1[\s_-]*5[\s_-]*0)[\s_-]*[tTwW][\s_-]*$'}, minItems: 1, maxItems: 64, description: 'Catalogue class ids (default the whole catalogue): MLC4T to MLC150T and MLC4W to MLC150W (GET /v1/vehicle-classes); case, spaces, - and _ are ignored.'}
        conditions: {type: array, items: {type: string, enum: [normal, caution, risk]}, description: Default all three.}
        currents_ms: {type: array, items: {type: number, minimum: 0, maximum: 5}, maxItems: 4, description: 'Default [0].'}
        speed_step_kmh: {type: number, minimum: 1, maximum: 10, default: 2.5}
        max_speed_kmh: {type: number, maximum: 120, default: 45}
        spacings_m: {type: array, items: {type: number, minimum: 1, maximum: 1000}, maxItems: 12, description: Convoy gaps (normal condition).}
        uncertainty: {$ref: '#/components/schemas/Uncertainty'}
        analysis: {type: object, description: As in an assessment request.}
    StudyClass:
      type: object
      properties:
        vehicle_class: {type: string}
        kind: {type: string, enum: [tracked, wheeled]}
        mlc: {type: integer}
        condition: {type: string, enum: [normal, caution, risk]}
        current_ms: {type: number}
        max_speed_kmh: {type: [number, 'null'], description: 'null: not permitted (see reason).'}
        utilisation: {type: number, description: 'Governing freeboard utilisation at max_speed_kmh (not permitted: at the speed that failed).'}
        daf_deflection: {type: [number, 'null']}
        governing_case: {type: string}
        reason: {type: string}
        nogo_speed_kmh: {type: [number, 'null'], description: "The next grid speed, solved NO-GO."}
        nogo_utilisation: {type: [number, 'null']}
        column: {oneOf: [{$ref: '#/components/schemas/ColumnResult'}, {type: 'null'}], description: 'The permitted column that moves the most vehicles per hour (null: no convoy study, or none permitted).'}
        columns: {type: array, items: {$ref: '#/components/schemas/ColumnResult'}, description: "Every grid gap's column."}
        cut_by_robustness: {oneOf: [{$ref: '#/components/schemas/Robust'}, {type: 'null'}], description: "The robust verdict that cut the line: its first NO-GO speed is GO at the nominal inputs and NO-GO across the box."}
        assessments: {type: integer}
        freeboard_limit: {type: [number, 'null'], description: 'The limit utilisation is judged against (a fraction of the depth).'}
        speeds:
          type: array
          description: "Utilisation and deflection DAF against speed from the line's last assessment of the vehicle alone: every speed it solved (grid and refined), the worst of its cases at each."
          items:
            type: object
            properties:
              speed_kmh: {type: number}
              go: {type: boolean}
              utilisation: {type: [number, 'null']}
              daf_deflection: {type: [number, 'null']}
              refined: {type: boolean, description: A speed the refinement solved between grid speeds.}
    CardEntry:
      type: object
      properties:
        condition: {type: string, enum: [normal, caution, risk]}
        current_ms: {type: number}
        heaviest_tracked:
          oneOf:
            - {type: 'null'}
            - {type: object, properties: {vehicle_class: {type: string}, mlc: {type: integer}, max_speed_kmh: {type: number}}}
        heaviest_wheeled:
          oneOf:
            - {type: 'null'}
            - {type: object, properties: {vehicle_class: {type: string}, mlc: {type: integer}, max_speed_kmh: {type: number}}}
    Study:
      type: object
      required: [id]
      properties:
        id: {type: string}
        status: {type: string, enum: [queued, running, succeeded, failed, cancelled]}
        progress:
          type: number
          minimum: 0
          maximum: 1
          description: Crossings done of `cases_expected` — a finished line counts its whole
            estimate, a running line its crossings (solved or reused) at its last heartbeat — and
            1 once succeeded. It moves as crossings finish.
        lines_done: {type: integer}
        line_count: {type: integer, description: Class × condition × current lines.}
        cases_expected:
          type: integer
          description: The crossings the study is expected to take, the denominator of
            `progress` — every grid speed GO, each assessment solving its bounding cases and one
            refinement bracket per lateral position; a line that stops at a NO-GO takes fewer,
            convoy assessments come on top.
        cancel_requested: {type: boolean}
        created_at: {type: string, format: date-time}
        started_at: {type: [string, 'null'], format: date-time}
        finished_at: {type: [string, 'null'], format: date-time}
        updated_at: {type: string, format: date-time}
        bridge: {type: string}
        submitted_by: {type: [string, 'null']}
        request: {$ref: '#/components/schemas/StudyRequest'}
        error: {type: [string, 'null']}
        cases_solved: {type: integer, description: "Crossings solved so far: finished lines, plus each running line's count at its last heartbeat."}
        cases_reused: {type: integer, description: Crossings taken from the outcome cache so far (counted the same way).}
        result:
          oneOf:
            - {type: 'null'}
            - type: object
              properties:
                classes: {type: array, items: {$ref: '#/components/schemas/StudyClass'}}
                card: {type: array, items: {$ref: '#/components/schemas/CardEntry'}}
                cases_solved: {type: integer}
                cases_reused: {type: integer}
                wall_s: {type: number}
        links: {type: object}
