openapi: 3.1.0
info:
  title: Quell REST API
  version: 0.1.0
  description: |
    Servo-error compensation with filtered B-splines (US 10,585,414 B2) as a service
    (contract C5). Started with `quell serve`. Bodies are JSON; C1 (plant), C2 (job) and
    C3 (result) are described by the JSON Schemas in proto/schemas.

    Errors are always `{"error": {"code", "field", "message"}}` where `field` is the JSON
    path of the offending value (`axes[1].desired[17]`) or "" when the error is not about
    one field. Codes: invalid_json, invalid_field, unknown_plant, too_many_samples,
    invalid_query, not_applicable (400); unauthorized (401); forbidden (403);
    not_found (404);
    method_not_allowed (405, with Allow); no_result, not_succeeded (409);
    too_large (413: the body), job_too_large (413: the job's estimated memory exceeds
    `--max-job-bytes`; the field is what drives it: axes[0].desired, settle_s or
    spline.control_points); header_too_large (431); unsupported_media_type (415);
    queue_full, shutting_down, too_many_connections (503, with Retry-After); result_damaged (500: a stored result
    failed its checksum; not served, run again on the next start); storage_error (507: the data directory
    took no write, disk full or not writable; nothing was stored); store_unavailable (503, with
    Retry-After: the PostgreSQL store cannot be reached; nothing was stored); internal (500, details only
    in the service's log).
    too_many_samples names `axes[i].desired` when the desired series alone exceeds
    `--max-samples`, and `settle_s` when the settle hold makes the axis exceed it.

    A refused request changes nothing stored.

    Access: with tenants configured (`--tokens FILE`, or `--token-file` for one tenant
    "admin"), every operation but GET /health and the dashboard's static files needs
    `Authorization: Bearer <token>`: 401 when it is missing or unknown, 403 when the tenant
    lacks the scope (read: GET and HEAD; submit: POST and DELETE; admin: everything). The
    check is made on the request's headers: a refused request's body is never read, and
    `Expect: 100-continue` is answered 100 only once authorized. A tenant sees, uses and
    cancels only the jobs and plants it created (another tenant's are 404); admin sees all,
    and owns the records stored before tenants existed. Job and plant views carry `owner`.
    Without tenants the service is open.
servers:
  - url: http://127.0.0.1:8080/api/v1
  - url: https://127.0.0.1:8080/api/v1
    description: with --tls-cert and --tls-key
security: [{bearer: []}, {}]
components:
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
      description: A tenant's token (quell serve --tokens / --token-file); without tenants, none.
  parameters:
    id:
      name: id
      in: path
      required: true
      schema: {type: string, pattern: '^[A-Za-z0-9_-]{1,64}$'}
  headers:
    RetryAfter:
      description: Seconds after which the queue probably has room again.
      schema: {type: integer, minimum: 1}
  schemas:
    Plant: {$ref: 'schemas/plant.schema.json'}
    Job: {$ref: 'schemas/job.schema.json'}
    Result: {$ref: 'schemas/result.schema.json'}
    Measurement: {$ref: 'schemas/measurement.schema.json'}
    MeasurementRecord: {$ref: 'schemas/measurement.schema.json#/$defs/record'}
    MeasurementList: {$ref: 'schemas/measurement.schema.json#/$defs/list'}
    MeasurementPlot: {$ref: 'schemas/measurement.schema.json#/$defs/plot'}
    PlantVersion:
      type: object
      required: [version, created_at, source, model]
      properties:
        id: {type: string, description: 'GET /plants/{id}/versions/{version} only'}
        version: {type: integer, minimum: 1}
        created_at: {type: string}
        source:
          oneOf:
            - {type: object, required: [kind], properties: {kind: {const: posted}}}
            - type: object
              required: [kind, job_id, measurement_id, from_version]
              properties:
                kind: {const: measurement}
                job_id: {type: string}
                measurement_id: {type: string}
                from_version: {type: integer}
        model: {$ref: 'schemas/plant.schema.json#/$defs/model'}
        fit_summary: {type: object, description: 'version 1 of an identified plant: its FRF fit; measured versions: prediction errors before/after, iterations, converged, samples_used'}
    PlantRef:
      type: object
      required: [id, version]
      properties: {id: {type: string}, version: {type: integer, minimum: 1}}
    SeriesJob:
      type: object
      required: [job_id, iteration, status, created_at, axes]
      properties:
        job_id: {type: string}
        iteration: {type: integer, minimum: 0, description: '0 for the root job, source + 1 for a learn_from job'}
        status: {enum: [queued, running, succeeded, failed, cancelled]}
        created_at: {type: string}
        learn_from: {type: object, description: 'the C2 learn_from, with the measurement used'}
        measurement: {type: string, description: "the job's newest measurement id"}
        axes:
          type: array
          items:
            type: object
            required: [name]
            properties:
              name: {type: string}
              plant: {$ref: '#/components/schemas/PlantRef'}
              predicted_rms_error: {type: number, description: finished jobs}
              measured_rms_error: {type: number, description: "from the job's newest measurement (position axes)"}
              learning: {type: object, description: 'C3 axes[i].learning of a learn_from job'}
    Error:
      type: object
      required: [error]
      properties:
        error:
          type: object
          required: [code, field, message]
          properties:
            code: {type: string}
            field: {type: string, description: 'JSON path of the offending value, or ""'}
            message: {type: string}
            line: {type: integer, description: 'G-code errors (field toolpath.gcode): the 1-based line'}
            word: {type: string, description: 'G-code errors: the word at fault ("G5", "X250", "R10")'}
    JobView:
      description: Status of a job, as returned by POST/GET/DELETE /jobs/{id} and GET /jobs.
      type: object
      required: [id, status, progress, created_at, axes, result_available]
      properties:
        id: {type: string}
        status: {enum: [queued, running, succeeded, failed, cancelled]}
        progress: {type: number, minimum: 0, maximum: 1, description: 'fraction done, from core while running'}
        created_at: {type: string, description: ISO 8601 UTC}
        started_at: {type: string}
        finished_at: {type: string}
        queue_position: {type: integer, description: 'queued jobs: how many are ahead'}
        series_id: {type: string, description: 'the learning series (root job id; GET /series/{id})'}
        iteration: {type: integer, description: 'position in the series: 0 root, source + 1 for learn_from'}
        learn_from: {type: object, description: 'learn_from jobs: the C2 learn_from with the measurement used'}
        cancel_requested: {type: boolean}
        owner: {type: string, description: 'the tenant that submitted it (absent without tenants, and for older jobs: admin only)'}
        result_available: {type: boolean}
        axes:
          type: array
          items:
            type: object
            required: [name]
            properties:
              name: {type: string}
              rms_error: {type: number, description: finished jobs}
              max_error: {type: number}
              uncompensated_rms_error: {type: number}
              uncompensated_max_error: {type: number}
              plant: {$ref: '#/components/schemas/PlantRef', description: 'stored plants: the version the axis used'}
              learning: {type: object, description: 'learn_from jobs, finished: C3 axes[i].learning'}
        contour:
          type: object
          properties:
            rms_error: {type: number}
            max_error: {type: number}
            uncompensated_rms_error: {type: number}
            uncompensated_max_error: {type: number}
        solver:
          type: object
          properties:
            status: {enum: [optimal, infeasible, max_iterations, ill_conditioned, cancelled]}
            iterations: {type: integer}
            solve_ms: {type: number}
        error:
          type: object
          properties:
            code: {type: string, description: 'solver status, solver_error, storage_error (the result could not be written to disk and was not kept) or requeue_failed'}
            message: {type: string}
    Plot:
      description: |
        A plot series, min/max-decimated to at most max_points x values: the samples are split
        into max_points/2 buckets and each contributes its minimum and maximum in the order they
        occur (at the bucket's first and last x), so every peak survives exactly.
      type: object
      required: [series, x, axes, y_label, points, source_points, decimated]
      properties:
        series: {type: string}
        x: {enum: [t, frequency_hz], description: name of the member holding the x values}
        t: {type: array, items: {type: number}, description: 'time, s (all series but spectrum)'}
        frequency_hz: {type: array, items: {type: number}, description: 'spectrum only'}
        y_label: {type: string}
        axes:
          type: array
          items:
            type: object
            required: [name, values]
            properties:
              name: {type: string, description: 'axis name, "contour", or "<output> from <input>" (coupling)'}
              values: {type: array, items: {type: number}, description: compensated}
              uncompensated: {type: array, items: {type: number}, description: 'the same quantity without compensation (error, contour, velocity, acceleration, spectrum)'}
              output: {type: string, description: 'coupling only: the output axis i of G_ij N p_j'}
              input: {type: string, description: 'coupling only: the input axis j (the driving axis)'}
        points: {type: integer}
        source_points: {type: integer}
        decimated: {type: boolean}
        job_id: {type: string}
  responses:
    Error400: {description: Invalid input, content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
    Error401: {description: Missing or unknown bearer token (with WWW-Authenticate Bearer), content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
    Error403: {description: The tenant lacks the scope of this operation, content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
    Error404: {description: No such resource, content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
    Error405: {description: Method not allowed (see Allow), content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
    Error409: {description: Conflict with the job's state, content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
    Error413: {description: Body larger than --max-body-bytes, content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
    Error415: {description: Body is not Content-Type application/json, content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
paths:
  /plants:
    get:
      summary: List stored plants, oldest first
      responses:
        '401': {$ref: '#/components/responses/Error401'}
        '403': {$ref: '#/components/responses/Error403'}
        '200':
          description: The plants
          content:
            application/json:
              schema:
                type: object
                properties:
                  plants: {type: array, items: {$ref: '#/components/schemas/Plant'}}
    post:
      summary: Store a C1 plant (a measured one is fitted first)
      description: |
        A plant of model type `frf` or `io_data` (or an FRF as `text/csv`) is fitted to a modal
        model of Eq. 1 before the 201 (on the request's handler thread, at most 20,000 points in
        the band per fit and points x modes^2 <= 2e6; more is a 400 on `frequency_hz` /
        `segment_length` or `modes`). What is stored is
        the fitted `modal` model with `fit` (quality) and `measurement` (the FRF, or the H1
        estimate with coherence) beside it; jobs that use the plant get the modal model.
        Bad data is refused by field: `model.frequency_hz[11]` (not increasing, <= 0),
        `model.real[3]` (not a number; NaN arrives as null), `model.modes` (too few points
        for the modes), `model.band_hz` (no point in the band); for CSV `line 7`, `modes`,
        `band_hz`.

        A coupled axis group's plant (`mimo_state_space`, `mimo_modal`; issue 21) is stored
        too, validated with its field (`model.c`), and listed with `inputs` and `outputs`. A
        model of type `frf_matrix` (`frequency_hz`, `real` and `imag` as
        [output][input][frequency], `modes`) is identified to a `mimo_modal` plant (shared poles
        by stacked vector fitting, rank-1 residue matrices) with `fit.per_channel`; frequencies x
        channels at most 20,000 (400 `model.frequency_hz`), that x modes^2 at most 2e6 (400
        `model.modes`). `GET /plants/{id}/frequency_response` of a MIMO plant is a 400.
      security: [{bearer: []}, {}]
      parameters:
        - {name: modes, in: query, schema: {type: integer, minimum: 1, maximum: 50}, description: 'text/csv only, required: modes to fit'}
        - {name: name, in: query, schema: {type: string}, description: 'text/csv only: the plant name'}
        - {name: band_hz, in: query, schema: {type: string, example: '5,200'}, description: 'text/csv only: LOW,HIGH in Hz, fit only this band'}
        - {name: unity_dc_gain, in: query, schema: {type: boolean, default: false}, description: 'text/csv only'}
        - {name: columns, in: query, schema: {enum: [auto, real_imag, magnitude_phase], default: auto}, description: 'text/csv only: without a header line, which columns follow frequency'}
      requestBody:
        required: true
        content:
          application/json: {schema: {$ref: '#/components/schemas/Plant'}}
          text/csv:
            schema: {type: string}
            example: "frequency_hz,real,imag\n1.0,0.998,-0.012\n1.1,0.997,-0.014\n"
            description: |
              A measured FRF: columns frequency (Hz), real, imag — or frequency, magnitude (dB),
              phase (deg) — separated by commas, semicolons, tabs or blanks; an optional header
              names them (units in brackets are ignored) and may add weight and coherence
              columns; '#' starts a comment line.
      responses:
        '403': {$ref: '#/components/responses/Error403'}
        '201':
          description: Stored; Location names it. Identified plants carry `fit` (not `measurement`).
          headers: {Location: {schema: {type: string}}}
          content: {application/json: {schema: {$ref: '#/components/schemas/Plant'}}}
        '400': {$ref: '#/components/responses/Error400'}
        '401': {$ref: '#/components/responses/Error401'}
        '413': {$ref: '#/components/responses/Error413'}
        '415': {description: 'Body neither application/json nor text/csv', content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
  /plants/{id}:
    parameters: [{$ref: '#/components/parameters/id'}]
    get:
      summary: One plant
      responses:
        '401': {$ref: '#/components/responses/Error401'}
        '403': {$ref: '#/components/responses/Error403'}
        '200': {description: 'The plant; an identified one with `fit` and `measurement`', content: {application/json: {schema: {$ref: '#/components/schemas/Plant'}}}}
        '404': {$ref: '#/components/responses/Error404'}
    delete:
      summary: Remove a plant (jobs already accepted keep their copy)
      security: [{bearer: []}, {}]
      responses:
        '403': {$ref: '#/components/responses/Error403'}
        '204': {description: Removed}
        '401': {$ref: '#/components/responses/Error401'}
        '404': {$ref: '#/components/responses/Error404'}
  /plants/{id}/frequency_response:
    parameters: [{$ref: '#/components/parameters/id'}]
    get:
      summary: Bode data and pole-zero map of a plant (and its measurement when identified)
      parameters:
        - {name: f_min, in: query, schema: {type: number, default: 1, exclusiveMinimum: 0}, description: Hz}
        - {name: f_max, in: query, schema: {type: number, default: 1000}, description: 'Hz; at most Nyquist for discrete plants'}
        - {name: points, in: query, schema: {type: integer, default: 400, minimum: 2, maximum: 20000}, description: log-spaced}
      responses:
        '401': {$ref: '#/components/responses/Error401'}
        '403': {$ref: '#/components/responses/Error403'}
        '200':
          description: Frequency response
          content:
            application/json:
              schema:
                type: object
                required: [frequency_hz, magnitude_db, phase_deg, poles, zeros, non_minimum_phase_zeros, dc_gain, stable, discrete]
                properties:
                  id: {type: string}
                  frequency_hz: {type: array, items: {type: number}}
                  magnitude_db: {type: array, items: {type: number}}
                  phase_deg: {type: array, items: {type: number}, description: unwrapped}
                  poles: {type: array, items: {type: array, items: {type: number}}, description: '[re, im], rad/s (or z for discrete plants)'}
                  zeros: {type: array, items: {type: array, items: {type: number}}}
                  non_minimum_phase_zeros: {type: array, items: {type: array, items: {type: number}}}
                  dc_gain: {type: [number, 'null']}
                  stable: {type: boolean}
                  discrete: {type: boolean}
                  sample_time_s: {type: number}
                  fit: {$ref: 'schemas/plant.schema.json#/$defs/fit'}
                  measurement:
                    description: |
                      Identified plants only: the measured points within [f_min, f_max] (every
                      k-th when more than 20,000), for the Bode overlay. The phase is unwrapped
                      and put on the model curve's branch (a multiple of 360 degrees).
                    type: object
                    required: [frequency_hz, magnitude_db, phase_deg, real, imag, points, source_points, decimated]
                    properties:
                      frequency_hz: {type: array, items: {type: number}}
                      magnitude_db: {type: array, items: {type: [number, 'null']}, description: 'null where the response is 0'}
                      phase_deg: {type: array, items: {type: number}}
                      real: {type: array, items: {type: number}}
                      imag: {type: array, items: {type: number}}
                      coherence: {type: array, items: {type: number}, description: 'io_data: coherence of the H1 estimate'}
                      points: {type: integer}
                      source_points: {type: integer, description: measured points in the range}
                      decimated: {type: boolean}
                      sample_time_s: {type: number}
        '400': {$ref: '#/components/responses/Error400'}
        '404': {$ref: '#/components/responses/Error404'}
  /jobs:
    get:
      summary: Jobs, newest first
      parameters:
        - {name: limit, in: query, schema: {type: integer, default: 100, minimum: 1, maximum: 10000}}
      responses:
        '401': {$ref: '#/components/responses/Error401'}
        '403': {$ref: '#/components/responses/Error403'}
        '200':
          description: The jobs
          content:
            application/json:
              schema:
                type: object
                properties:
                  jobs: {type: array, items: {$ref: '#/components/schemas/JobView'}}
        '400': {$ref: '#/components/responses/Error400'}
    post:
      summary: Queue a C2 job
      description: |
        Validated completely and written to disk before the 202; runs on the worker pool.

        An axis with `plant_id` may give `plant_version` (default: the newest at submission);
        the job records the version (JobView and C3 `axes[i].plant`).

        `learn_from {job_id, measurement?, gain?, regularization?, update_model?}`: the next
        iteration of a learning loop. Everything else may be left out; it is inherited from the
        source job (fields given override; `spline`, `settle_s` and `sample_time_s` must equal
        the source's, `axes` must keep its names and desired lengths; `lookahead.mode` must be
        full). Per axis p_k = the source's control points, e_k = source desired - aligned
        measured output (acceleration measurements: desired - the refined model's predicted
        position), noise = the measurement's prediction_error_after.rms; the plant is the
        measurement's refined model when update_model (default) and the axis was refined,
        else the source's. Errors: unknown job (400, `learn_from.job_id`), source not succeeded
        (409, `learn_from.job_id`), measurement unknown, of another job, or none yet (400,
        `learn_from.measurement`). The result adds `learn_from`, `series_id` and
        `axes[i].learning`.

        `coupled [{axes, plant | plant_id (+ plant_version)}]` (claim 11): axes whose dynamics
        are coupled, solved jointly through one MIMO plant, inline or stored (`plant_id` of a
        MIMO plant; an axis' `plant_id` of one is refused at `axes[i].plant_id`): `model.type`
        `mimo_state_space` with `a`, `b` (nx x axes), `c` (axes x nx), `d`, optional
        `sample_time_s`; or `mimo_modal` with modes of `frequency_hz`, `damping_ratio`,
        `input_shape`, `output_shape`, optional `output_velocity_shape`, `input_velocity_shape`. A grouped axis gives no
        `plant`; full or limited look-ahead (each window one joint solve); no `compare`. The result
        adds `coupled[]`: per-axis FBS (diagonal channels only) run on the coupled plant, the
        cross-coupling terms and the `lookahead` used (limited: W, B and the windows).

        `toolpath {gcode | polyline}` with `machine` (instead of `axes`; issue 17): the toolpath
        is planned on the machine (exact arcs, junction-deviation corners, look-ahead, per-axis
        velocity/acceleration limits, optional S-curve) at `machine.sample_time_s`; the machine
        axes with a plant become the job's axes, the others are carried. Defaults for a
        toolpath job: knots every 10 ms, limited look-ahead of 40 knot spans committing half,
        settle_s 0.3 s.
        G-code errors are 400 with `field` `toolpath.gcode`, `line` and `word`; a plan longer
        than `--max-samples` is 400 `too_many_samples` with `field` `toolpath`. The result adds
        `toolpath` (planned axes, path speed, passthrough commands with their samples).
      security: [{bearer: []}, {}]
      requestBody:
        required: true
        content: {application/json: {schema: {$ref: '#/components/schemas/Job'}}}
      responses:
        '403': {$ref: '#/components/responses/Error403'}
        '202':
          description: Queued; Location names it
          headers: {Location: {schema: {type: string}}}
          content: {application/json: {schema: {$ref: '#/components/schemas/JobView'}}}
        '400': {$ref: '#/components/responses/Error400'}
        '401': {$ref: '#/components/responses/Error401'}
        '413': {$ref: '#/components/responses/Error413'}
        '415': {$ref: '#/components/responses/Error415'}
        '503':
          description: Queue full or shutting down
          headers: {Retry-After: {$ref: '#/components/headers/RetryAfter'}}
          content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}
  /jobs/{id}:
    parameters: [{$ref: '#/components/parameters/id'}]
    get:
      summary: Status of a job, with progress 0..1
      responses:
        '401': {$ref: '#/components/responses/Error401'}
        '403': {$ref: '#/components/responses/Error403'}
        '200': {description: Status, content: {application/json: {schema: {$ref: '#/components/schemas/JobView'}}}}
        '404': {$ref: '#/components/responses/Error404'}
    delete:
      summary: Cancel a job, or delete a finished one
      description: |
        A queued job is cancelled at once (200). A running job (202) stops at core's next
        axis or look-ahead window; its result is discarded. A finished job (succeeded, failed,
        cancelled) is deleted with its record, result and measurements (204). `quell serve
        --retention-max-jobs / --retention-max-bytes / --retention-max-age` delete the oldest
        finished jobs the same way.
      security: [{bearer: []}, {}]
      responses:
        '403': {$ref: '#/components/responses/Error403'}
        '200': {description: Cancelled, content: {application/json: {schema: {$ref: '#/components/schemas/JobView'}}}}
        '202': {description: Cancelling, content: {application/json: {schema: {$ref: '#/components/schemas/JobView'}}}}
        '204': {description: Deleted (the job had finished)}
        '401': {$ref: '#/components/responses/Error401'}
        '404': {$ref: '#/components/responses/Error404'}
  /jobs/{id}/result:
    parameters: [{$ref: '#/components/parameters/id'}]
    get:
      summary: The C3 result (JSON), or CSV with Accept text/csv
      parameters:
        - {name: series, in: query, schema: {enum: [all]}, description: 'also axes[].desired and axes[].uncompensated_output'}
      responses:
        '401': {$ref: '#/components/responses/Error401'}
        '403': {$ref: '#/components/responses/Error403'}
        '200':
          description: The result
          content:
            application/json: {schema: {$ref: '#/components/schemas/Result'}}
            text/csv:
              schema: {type: string}
              example: "t,x_desired,x_command,x_predicted,y_desired,y_command,y_predicted\r\n0,0,0,0,0,0,0\r\n"
        '404': {$ref: '#/components/responses/Error404'}
        '409': {$ref: '#/components/responses/Error409'}
  /jobs/{id}/result.gcode:
    parameters: [{$ref: '#/components/parameters/id'}]
    get:
      summary: A toolpath job's compensated command as G-code
      description: |
        G1 moves at whole multiples of the sample time, decimated so that every sample lies
        within `chord_tolerance_mm` of its move at the same time (constant speed along each
        move), F = 60 * move length / move time (mm/min; E-only moves by |delta E|, still spans
        as G4), compensated axes from the command, carried axes (no plant: Z, E) as planned,
        passthrough commands (M, T, S) at their samples, G28 as a comment (it is planned as a
        rapid). A header names the job and the assumption: the machine's planner runs each move
        at its F without acceleration, junction or smoothing of its own.
      parameters:
        - {name: chord_tolerance_mm, in: query, schema: {type: number, default: 0.001, exclusiveMinimum: 0, maximum: 10}}
      responses:
        '401': {$ref: '#/components/responses/Error401'}
        '403': {$ref: '#/components/responses/Error403'}
        '200':
          description: The G-code
          content:
            text/x-gcode:
              schema: {type: string}
              example: "; Quell: the compensated command of job ...\nG21 ; millimetres\nG1 X0.001000 Y0.000200 F6.1200\n"
        '400': {$ref: '#/components/responses/Error400'}
        '404': {$ref: '#/components/responses/Error404'}
        '409': {$ref: '#/components/responses/Error409'}
  /jobs/{id}/plot/{series}:
    parameters:
      - {$ref: '#/components/parameters/id'}
      - name: series
        in: path
        required: true
        description: |
          desired, command, predicted, uncompensated (positions per axis); error (desired minus
          output, with the uncompensated error beside it); contour (distance of the output to the
          desired path, 2+ axes); velocity, acceleration (of the command; uncompensated = of the
          desired); spectrum (single-sided amplitude spectrum 2|X|/N of the output acceleration,
          before and after, x = frequency_hz); coupling (each coupled group's cross-coupling
          terms G_ij N p_j, C3 coupled[].cross_coupling[].series, one line per ordered pair
          named "<output> from <input>" with output and input; 400 not_applicable for a job
          without coupled groups). Append ".svg" for a rendered picture.
        schema:
          type: string
          pattern: '^(desired|command|predicted|uncompensated|error|contour|velocity|acceleration|spectrum|coupling)(\.svg)?$'
    get:
      summary: Decimated plot data (or SVG)
      parameters:
        - {name: max_points, in: query, schema: {type: integer, default: 2000, minimum: 2, maximum: 200000}}
      responses:
        '401': {$ref: '#/components/responses/Error401'}
        '403': {$ref: '#/components/responses/Error403'}
        '200':
          description: Plot data
          content:
            application/json: {schema: {$ref: '#/components/schemas/Plot'}}
            image/svg+xml: {schema: {type: string}}
        '400': {$ref: '#/components/responses/Error400'}
        '404': {$ref: '#/components/responses/Error404'}
        '409': {$ref: '#/components/responses/Error409'}
  /plants/{id}/versions:
    parameters: [{$ref: '#/components/parameters/id'}]
    get:
      summary: Every version of a stored plant, oldest first
      description: |
        POST /plants stores version 1; a measurement whose refined model predicts the run better
        than the job's model stores the next version (GET /plants/{id} then returns it, with
        "version"). Old versions stay; DELETE /plants/{id} removes all. A plant replaced under
        the same id (seed preload, DDS) starts again at version 1.
      responses:
        '401': {$ref: '#/components/responses/Error401'}
        '403': {$ref: '#/components/responses/Error403'}
        '200':
          description: The versions
          content:
            application/json:
              schema:
                type: object
                required: [id, versions]
                properties:
                  id: {type: string}
                  versions: {type: array, items: {$ref: '#/components/schemas/PlantVersion'}}
        '404': {$ref: '#/components/responses/Error404'}
  /plants/{id}/versions/{version}:
    parameters:
      - {$ref: '#/components/parameters/id'}
      - {name: version, in: path, required: true, schema: {type: integer, minimum: 1}}
    get:
      summary: One version of a stored plant
      responses:
        '401': {$ref: '#/components/responses/Error401'}
        '403': {$ref: '#/components/responses/Error403'}
        '200': {description: The version, content: {application/json: {schema: {$ref: '#/components/schemas/PlantVersion'}}}}
        '404': {$ref: '#/components/responses/Error404'}
  /jobs/{id}/measurements:
    parameters: [{$ref: '#/components/parameters/id'}]
    post:
      summary: Add a measured run of a succeeded job (C7); refines its plants
      description: |
        JSON (schemas/measurement.schema.json) or CSV (Content-Type text/csv): a header row,
        then one row per sample; column `t` (s, uniform within 1 % of a sample: gives the
        sample time) or query `sample_time_s`; per axis a column `<axis>` or `<axis>.output`,
        optionally `<axis>.command`; query `quantity` (position|acceleration, all axes),
        `delay_samples`, `update_plants`, `job_id`. Samples are indexed like the job's command
        (desired + settle hold). JSON and CSV give the same record.

        Per axis: the job's model predicts the measured quantity from the executed command; one
        delay for the whole measurement (given, or estimated on the first position axis within
        min(200, samples/4): by the cross-correlation, checked by that axis's refinement when
        its plant is modal - a model error looks like a delay, and a modal model absorbs a
        latency of a few ms, so give delay_samples when the latency is known); with update_plants (default) a modal plant is refined from the run
        (output-error fit, DC gain kept) and, when the job used a stored plant and the refined
        model predicts better (after.rms < before.rms), stored as its next version. Position
        axes report the measured tracking error desired - aligned measurement (with the refined
        model filling the last delay samples). The fit runs before the 201 (on a handler thread,
        ~0.1-0.5 s per axis at 10^4 samples; bounded by the job budget --max-samples per axis).
        The 201 comes only after the record (and any plant version) is durably stored.

        400 (field named, nothing stored): job_id of another job (`job_id`); sample time
        different from the job's (`sample_time_s`); unknown or repeated axis (`axes[i].name`);
        a job axis not measured (`axes`); wrong length (`axes[i].output`, both lengths in the
        message); non-finite sample (`axes[i].output[17]`); `command` likewise; negative delay
        or one leaving less than half the samples (`delay_samples`); more samples than the job
        budget (`axes[i].output`). 404 unknown job; 409 (not_succeeded) a job that has not
        succeeded.
      security: [{bearer: []}, {}]
      parameters:
        - {name: sample_time_s, in: query, schema: {type: number}, description: CSV only}
        - {name: quantity, in: query, schema: {enum: [position, acceleration]}, description: CSV only}
        - {name: delay_samples, in: query, schema: {type: integer, minimum: 0}, description: CSV only}
        - {name: update_plants, in: query, schema: {type: boolean}, description: CSV only}
        - {name: job_id, in: query, schema: {type: string}, description: CSV only}
      requestBody:
        required: true
        content:
          application/json: {schema: {$ref: '#/components/schemas/Measurement'}}
          text/csv:
            schema: {type: string}
            example: "t,x,y\n0,0,0\n0.001,0.00001,0.00002\n"
      responses:
        '403': {$ref: '#/components/responses/Error403'}
        '201':
          description: The stored record (without sample series); Location names it
          content: {application/json: {schema: {$ref: '#/components/schemas/MeasurementRecord'}}}
        '400': {$ref: '#/components/responses/Error400'}
        '401': {$ref: '#/components/responses/Error401'}
        '404': {$ref: '#/components/responses/Error404'}
        '409': {$ref: '#/components/responses/Error409'}
        '413': {$ref: '#/components/responses/Error413'}
        '415': {$ref: '#/components/responses/Error415'}
    get:
      summary: "The job's measurements, oldest first, without sample series"
      responses:
        '401': {$ref: '#/components/responses/Error401'}
        '403': {$ref: '#/components/responses/Error403'}
        '200': {description: The records, content: {application/json: {schema: {$ref: '#/components/schemas/MeasurementList'}}}}
        '404': {$ref: '#/components/responses/Error404'}
  /jobs/{id}/measurements/{mid}:
    parameters:
      - {$ref: '#/components/parameters/id'}
      - {name: mid, in: path, required: true, schema: {type: string}}
    get:
      summary: One measurement with its series (axes[i].output, axes[i].command = the executed command)
      responses:
        '401': {$ref: '#/components/responses/Error401'}
        '403': {$ref: '#/components/responses/Error403'}
        '200': {description: The record, content: {application/json: {schema: {$ref: '#/components/schemas/MeasurementRecord'}}}}
        '404': {$ref: '#/components/responses/Error404'}
  /jobs/{id}/measurements/{mid}/plot:
    parameters:
      - {$ref: '#/components/parameters/id'}
      - {name: mid, in: path, required: true, schema: {type: string}}
    get:
      summary: Overlay for the dashboard, min/max-decimated like /plot/{series}
      description: |
        Per axis, in the measured quantity (position; acceleration axes: all four curves as
        accelerations): desired (with settle hold), predicted (the job's own prediction),
        measured (aligned by the delay), refined_predicted (the refined model's prediction of
        the executed command; the job's model when the plant was not refined).
      parameters:
        - {name: max_points, in: query, schema: {type: integer, default: 2000, minimum: 2, maximum: 200000}}
      responses:
        '401': {$ref: '#/components/responses/Error401'}
        '403': {$ref: '#/components/responses/Error403'}
        '200': {description: Plot data, content: {application/json: {schema: {$ref: '#/components/schemas/MeasurementPlot'}}}}
        '400': {$ref: '#/components/responses/Error400'}
        '404': {$ref: '#/components/responses/Error404'}
        '409': {$ref: '#/components/responses/Error409'}
  /series:
    get:
      summary: Learning series (loops of learn_from jobs)
      description: |
        Every job belongs to exactly one series: a job without learn_from is the root of its own
        (series id = its job id, iteration 0); a learn_from job joins its source's series with
        iteration = source's + 1. This list shows only the series that are loops (two jobs or
        more) or have a measurement (ready for their next iteration); GET /series/{id} answers
        for every job's series. Newest activity first.
      responses:
        '401': {$ref: '#/components/responses/Error401'}
        '403': {$ref: '#/components/responses/Error403'}
        '200':
          description: The series
          content:
            application/json:
              schema:
                type: object
                required: [series]
                properties:
                  series:
                    type: array
                    items:
                      type: object
                      required: [id, jobs, newest]
                      properties:
                        id: {type: string}
                        jobs: {type: integer, description: number of jobs}
                        newest: {type: object, properties: {job_id: {type: string}, iteration: {type: integer}, status: {type: string}, created_at: {type: string}}}
  /series/{id}:
    parameters: [{$ref: '#/components/parameters/id'}]
    get:
      summary: The jobs of one series, by iteration
      responses:
        '401': {$ref: '#/components/responses/Error401'}
        '403': {$ref: '#/components/responses/Error403'}
        '200':
          description: The series
          content:
            application/json:
              schema:
                type: object
                required: [id, jobs]
                properties:
                  id: {type: string}
                  jobs: {type: array, items: {$ref: '#/components/schemas/SeriesJob'}}
        '404': {$ref: '#/components/responses/Error404'}
  /health:
    get:
      summary: Liveness (also at /health)
      security: []
      responses:
        '200':
          description: Alive
          content:
            application/json:
              schema:
                type: object
                properties:
                  status: {const: ok}
                  version: {type: string}
                  uptime_s: {type: number}
                  workers: {type: integer}
                  queue_depth: {type: integer}
                  queue_capacity: {type: integer}
                  progress_reporting: {type: boolean, description: 'core reports progress and honours cancel while solving'}
                  store_at_start:
                    type: object
                    description: 'what the start-up check of --data found: finished jobs whose outcome or result was damaged (each runs again from its job record), jobs re-queued, warnings logged'
                    properties:
                      damaged_outcomes: {type: integer}
                      damaged_results: {type: integer}
                      requeued: {type: integer}
                      warnings: {type: integer}
                  replica: {type: string, description: 'the replica that answered (--replica-id; default hostname-pid)'}
                  store:
                    type: object
                    description: 'the store as this replica last reached it (PostgreSQL: the lease keeper''s last round trip, about every lease/3)'
                    properties:
                      backend: {enum: [files, postgresql]}
                      reachable: {type: boolean}
  /whoami:
    get:
      summary: The tenant this request's token names (the dashboard shows it)
      responses:
        '200':
          description: Who is asking
          content:
            application/json:
              schema:
                type: object
                required: [access, tenant, admin]
                properties:
                  access: {enum: [open, tokens], description: 'open: no tenants configured'}
                  tenant: {type: [string, 'null']}
                  admin: {type: boolean}
        '401': {$ref: '#/components/responses/Error401'}
  /metrics:
    get:
      summary: Prometheus text metrics (also at /metrics)
      description: |
        quell_http_requests_total{method,route,status}, quell_http_request_seconds_total,
        quell_job_queue_depth, quell_job_queue_capacity, quell_workers, quell_jobs{status},
        quell_solve_seconds (histogram), quell_http_connections,
        quell_http_connections_max, quell_http_connections_refused_total (503 at
        --max-connections).
      responses:
        '401': {$ref: '#/components/responses/Error401'}
        '403': {$ref: '#/components/responses/Error403'}
        '200':
          description: Metrics
          content: {text/plain: {schema: {type: string}}}
