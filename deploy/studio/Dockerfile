# The teaching studio (`helplab serve`) as a container image: built in one stage, run in another
# that holds only the binary (the pages of web/ are embedded in it) and runs as a non-root user,
# with the database on a volume. Build from the repository's root:
#   docker build -f deploy/studio/Dockerfile -t helplab-studio .
# README.md beside this file says how to run it behind a TLS proxy.

FROM rust:1.89-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --locked -p helplab \
 && install -m 0755 target/release/helplab /usr/local/bin/helplab

FROM debian:bookworm-slim
RUN useradd --system --uid 10001 --home-dir /data --shell /usr/sbin/nologin helplab \
 && mkdir -p /data /study && chown helplab:helplab /data
COPY --from=build /usr/local/bin/helplab /usr/local/bin/helplab
USER helplab
VOLUME ["/data"]
EXPOSE 7878
# Inside the container the studio listens on every address, so that the published port reaches
# it; publish it on the host's loopback only (-p 127.0.0.1:7878:7878) and put the TLS proxy in
# front. Mount the study file at /study/study.toml.
ENTRYPOINT ["/usr/local/bin/helplab"]
CMD ["serve", "--addr", "0.0.0.0:7878", "--db", "/data/helplab.db", "--study", "/study/study.toml", "--token-file", "/data/researcher-token"]
