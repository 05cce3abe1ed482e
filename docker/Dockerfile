# ans on Debian 12: the same packages as a workstation (scripts/install-deps.sh), a Release build, and the `ans`
# binary as the entry point of a runtime image without compilers, headers or test tools. From the repository root:
#   docker build -f docker/Dockerfile -t ans .
FROM debian:12 AS build

ENV DEBIAN_FRONTEND=noninteractive
WORKDIR /src
# Dependencies first, so source edits do not reinstall them.
COPY scripts/install-deps.sh scripts/install-deps.sh
RUN apt-get update && scripts/install-deps.sh && rm -rf /var/lib/apt/lists/*

COPY . .
RUN rm -rf build && JOBS=$(nproc) scripts/build.sh -DANS_BUILD_TESTS=OFF -DANS_BUILD_BENCHMARKS=OFF

FROM debian:12

ENV DEBIAN_FRONTEND=noninteractive
COPY scripts/install-deps.sh /tmp/install-deps.sh
RUN apt-get update && /tmp/install-deps.sh --runtime && rm -rf /var/lib/apt/lists/* /tmp/install-deps.sh
# ans finds its QoS profiles next to its binary.
COPY --from=build /src/build/ans /src/build/ans_profiles.xml /usr/local/bin/
# Shipped models (`--weights ans-small`) where ans looks for them: <binary>/../share/ans/models.
COPY --from=build /src/models /usr/local/share/ans/models
# Fail the build, not the first run, if a runtime library is missing.
RUN ldd /usr/local/bin/ans | (! grep "not found") && ans version

# DDS: discovery server 11811/udp; participants use 7400 + 250 * domain and up (UDP).
EXPOSE 11811/udp
ENTRYPOINT ["/usr/local/bin/ans"]
CMD ["--help"]
