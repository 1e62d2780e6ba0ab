# volmesh in a container, for Docker, Kubernetes jobs or Apptainer (apptainer build volmesh.sif docker-daemon://volmesh:latest).
#   docker build -f docker/Dockerfile -t volmesh .
#   docker run --rm -v "$PWD:/data" volmesh info /data/scan.nrrd
#   docker run --rm -v "$PWD:/data" volmesh mesh /data/seg.nrrd -o /data/seg.vtu
#   docker run --rm -v "$PWD:/data" volmesh batch /data/cases.csv --out /data/runs --jobs 4
# Kubernetes: a Job whose container runs this image with args ["batch", "/data/cases.csv", "--out", "/data/runs"]
# (an indexed Job can pass "--case-index" from JOB_COMPLETION_INDEX + 1, as the SLURM array script does).
FROM debian:bookworm

COPY . /src/volmesh
# The same dependency script as a bare machine, then a release build installed on the PATH.
RUN bash /src/volmesh/docker/install-deps.sh --build \
 && cmake -S /src/volmesh -B /src/volmesh/build -G Ninja -DCMAKE_BUILD_TYPE=Release -DVOLMESH_TESTS=OFF \
 && cmake --build /src/volmesh/build \
 && install -m 755 /src/volmesh/build/bin/volmesh /usr/local/bin/volmesh \
 && install -D -m 755 /src/volmesh/build/slicer/VolmeshTetMesh /usr/local/lib/volmesh/slicer/VolmeshTetMesh \
 && mkdir -p /usr/local/share/volmesh && cp -r /src/volmesh/pipelines/workflow /src/volmesh/pipelines/slurm /usr/local/share/volmesh/ \
 && rm -rf /src/volmesh/build /var/lib/apt/lists/*

WORKDIR /data
ENTRYPOINT ["volmesh"]
CMD ["--help"]
