# Stance on Debian bookworm: a build stage with the toolchain, a small runtime stage.
#   docker build -f docker/Dockerfile -t stance .
#   docker run --rm stance                 # the demo; add arguments, e.g. --method bfgs
FROM debian:bookworm AS build
WORKDIR /src
COPY scripts/install-deps.sh scripts/install-deps.sh
RUN ./scripts/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . .
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DSTANCE_BUILD_TESTS=OFF \
      -DSTANCE_BUILD_BENCH=OFF \
 && cmake --build build --target stance-demo stance-figure

FROM debian:bookworm-slim
RUN apt-get update -qq && apt-get install -y -qq --no-install-recommends libstdc++6 \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/build/server/demo/stance-demo /usr/local/bin/stance-demo
COPY --from=build /src/build/server/figure/stance-figure /usr/local/bin/stance-figure
COPY --from=build /src/server/figures /usr/share/stance/figures
ENTRYPOINT ["stance-demo"]
