# Pontoon job service. Build from the repository root:
#   docker build -f docker/Dockerfile -t pontoon .
#   docker run -p 8080:8080 -v pontoon-data:/data pontoon
# Migrations and the OpenAPI document are compiled into the binary.
# It listens on 0.0.0.0 inside the container: every route but /v1/health and /v1/ready needs an
# API key, and the first start prints an approver key once (docker logs). The permit signing key
# is created beside the database on the /data volume (mode 0600). PONTOON_AUTH=off is refused
# on this address.

FROM rust:1.95-bookworm AS build
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY src src
COPY benches benches
COPY migrations migrations
COPY openapi openapi
RUN cargo build --release --locked --bin pontoon \
 && strip target/release/pontoon

FROM debian:bookworm-slim
RUN apt-get update \
 && apt-get install -y --no-install-recommends ca-certificates \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --home-dir /data --shell /usr/sbin/nologin pontoon \
 && mkdir -p /data && chown pontoon:pontoon /data
COPY --from=build /src/target/release/pontoon /usr/local/bin/pontoon
USER pontoon
WORKDIR /data
VOLUME ["/data"]
ENV PONTOON_ADDR=0.0.0.0:8080 \
    PONTOON_DATABASE_URL=sqlite:///data/pontoon.db \
    PONTOON_LOG_FORMAT=json
EXPOSE 8080
ENTRYPOINT ["pontoon", "serve"]
