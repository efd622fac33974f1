# Pontoon on several nodes: PostgreSQL, one API node and N worker nodes (README, "Several
# machines"; docs/service.md, "Several nodes"). From the repository root:
#
#   export PONTOON_DB_PASSWORD=$(openssl rand -hex 16)
#   docker compose -f docker/compose.yaml up --build --scale worker=3
#   docker compose -f docker/compose.yaml logs api | grep PONTOON_KEY    # the first approver key
#
# The API node queues and answers (it solves nothing: --workers 0); each worker node claims
# work from the shared queue with its own signing key, registered in the database's keyring,
# so every permit verifies on every node. Add or remove workers at any time with --scale; a
# worker that stops hands its running work back, one that dies loses it for one lease (30 s).

name: pontoon

services:
  db:
    image: postgres:15
    environment:
      POSTGRES_USER: pontoon
      POSTGRES_DB: pontoon
      POSTGRES_PASSWORD: ${PONTOON_DB_PASSWORD:?set PONTOON_DB_PASSWORD}
    # Several worker nodes hold up to 32 connections each.
    command: ["postgres", "-c", "max_connections=400"]
    volumes:
      - db-data:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U pontoon -d pontoon"]
      interval: 2s
      timeout: 5s
      retries: 30

  api:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: pontoon
    # The image's entrypoint is `pontoon serve`: the API only.
    command: ["--workers", "0"]
    environment:
      PONTOON_DATABASE_URL: postgres://pontoon:${PONTOON_DB_PASSWORD}@db/pontoon
      PONTOON_SIGNING_KEY_FILE: /data/api.signing-key
    ports:
      - "8080:8080"
    volumes:
      - api-data:/data
    depends_on:
      db:
        condition: service_healthy

  worker:
    image: pontoon
    # One key per worker node, in its own file on the shared volume (named by the container's
    # host name); for one shared key instead, mount a key file as a secret and point
    # PONTOON_SIGNING_KEY_FILE at it.
    entrypoint: ["sh", "-c", "exec pontoon worker --signing-key-file /data/$$(hostname).signing-key"]
    environment:
      PONTOON_DATABASE_URL: postgres://pontoon:${PONTOON_DB_PASSWORD}@db/pontoon
      PONTOON_WORKERS: "2"
      # A new container is a new worker with a new key file; permits that workers since
      # gone signed keep verifying (the keyring holds their public halves), so creating a key
      # is what the operator wants here (docs/service.md, "Signed permits").
      PONTOON_NEW_SIGNING_KEY: "1"
    volumes:
      - worker-keys:/data
    depends_on:
      api:
        condition: service_started
    deploy:
      replicas: 2

volumes:
  db-data:
  api-data:
  worker-keys:
