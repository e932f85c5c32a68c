# rmgs-server --config: every key with its default (config/frontend.yaml and
# config/mapping.yaml list the pipeline's sections, which may be added here too).
server:
  host: 127.0.0.1          # bind address; loopback unless configured otherwise
  grpc_port: 50051         # 0: any free port (printed as `listening grpc=HOST:PORT`)
  http_port: 8080          # the browser viewer (HTTP + WebSocket); 0: any free port,
                           # printed as `listening http=HOST:PORT`; -1: no viewer
  data_dir: data/server    # maps and session outputs
  max_sessions: 4          # concurrent sessions; beyond: RESOURCE_EXHAUSTED
  max_message_mib: 64      # largest gRPC message accepted
  token_file: ""           # bearer token file (first line); empty: no authentication
  tls:
    cert: ""               # PEM certificate chain; with key: TLS, else plaintext
    key: ""
  finish_refine_s: 60      # end-of-session refinement when FinishSession gives no budget
  max_refine_s: 1800       # the most a client's refinement_iterations may take
  ingest_capacity: 512     # packets queued per session before StreamSensors waits
  ingest_capacity_mib: 256 # the same queue's bound in MiB (whichever comes first)
  checkpoint_every_segments: 5  # map-store checkpoint period while a session runs
  idle_finish_s: 600       # finish a session whose client left this long ago (no open
                           # stream); until then it can be resumed; 0: never
viewer:
  tile_size_m: 8           # edge of a tile cube (m): 65535 position steps, 0.12 mm
  publish_period_s: 0.5    # how often a watched map is snapshotted and re-tiled
  send_buffer_bytes: 4194304  # per client: unacknowledged socket bytes before it waits
  sh1: true                # tiles carry SH degree 1 when the map has it
  web_root: ""             # the built web app; empty: installed share/rmgs/web, else web/dist
