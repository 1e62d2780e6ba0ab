# volmesh in a container, for Docker, Kubernetes jobs or Apptainer (apptainer build volmesh.sif docker-daemon://volmesh:latest).
#   docker build -f docker/Dockerfile -t volmesh .
#   docker run --rm -v "$PWD:/data" volmesh info /data/scan.nrrd
FROM debian:bookworm

COPY . /src/volmesh
# The same dependency script as a bare machine, then a release build installed on the PATH.
RUN bash /src/volmesh/docker/install-deps.sh \
 && cmake -S /src/volmesh -B /src/volmesh/build -G Ninja -DCMAKE_BUILD_TYPE=Release -DVOLMESH_TESTS=OFF \
 && cmake --build /src/volmesh/build \
 && install -m 755 /src/volmesh/build/bin/volmesh /usr/local/bin/volmesh \
 && rm -rf /src/volmesh/build /var/lib/apt/lists/*

WORKDIR /data
ENTRYPOINT ["volmesh"]
CMD ["--help"]
