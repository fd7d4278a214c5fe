# The magnets binary for cluster jobs (benches/cluster/table2-indexed-job.yaml).
#   docker build -t magnets:latest -f benches/cluster/Dockerfile .
FROM rust:1-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --locked --bin magnets
FROM debian:bookworm-slim
RUN apt-get update && apt-get install -y --no-install-recommends libegl1 libegl-mesa0 libgl1-mesa-dri \
    && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/target/release/magnets /usr/local/bin/magnets
WORKDIR /work
ENTRYPOINT []
