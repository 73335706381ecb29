# quell serve (REST, dashboard, DDS) and the example DDS controller, which streams the seed
# butterfly to it over DDS. From the repository root:
#
#   docker compose -f docker/compose.yaml up --build
#   curl -s 127.0.0.1:8080/api/v1/health          # the dashboard: http://127.0.0.1:8080/
#
# DDS between the two containers runs on the compose network with the participant profile
# quell_network of proto/quell_qos.xml (installed as share/quell/quell_qos.xml, which the image
# also names in FASTRTPS_DEFAULT_PROFILES_FILE); quell_loopback, the default, would not leave a
# container. The REST port is published on the host's loopback only.
name: quell

x-image: &image
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: quell:latest

services:
  quell:
    <<: *image
    command:
      - quell
      - serve
      - --listen
      - 0.0.0.0:8080
      - --data
      - /var/lib/quell
      - --web-root
      - /opt/quell/share/quell/web
      - --dds-domain
      - "0"
      - --dds-qos
      - /opt/quell/share/quell/quell_qos.xml
      - --dds-profile
      - quell_network
      - --preload-seed
      # The container port is reachable only through the loopback mapping below.
      - --allow-remote-without-token
    ports:
      - "127.0.0.1:8080:8080"
    volumes:
      - quell-data:/var/lib/quell
    healthcheck:
      test: ["CMD", "/opt/quell/share/quell/healthcheck.sh", "127.0.0.1", "8080"]
      interval: 10s
      timeout: 3s
      retries: 5
      start_period: 10s
    stop_grace_period: 35s  # quell serve lets running jobs finish for --grace-seconds 30
    restart: unless-stopped

  controller:
    <<: *image
    # Streams the seed butterfly (installed with the seed data) and prints latency statistics.
    command:
      - quell-controller
      - --dds-domain
      - "0"
      - --dds-qos
      - /opt/quell/share/quell/quell_qos.xml
      - --dds-profile
      - quell_network
      - --job
      - /opt/quell/share/quell/seed_butterfly_job.json
      - --wait
      - "30"
    depends_on:
      quell:
        condition: service_healthy
    restart: "no"

volumes:
  quell-data:
