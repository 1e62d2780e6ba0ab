# volmesh in a container: the volmesh command (the entrypoint), the 3D Slicer CLI module
# (/usr/local/lib/volmesh/slicer/VolmeshTetMesh), the Snakemake workflow and the SLURM array script
# (/usr/local/share/volmesh/{workflow,slurm}), the bundled images (/usr/local/share/volmesh/testdata) and
# the licence (/usr/local/share/doc/volmesh/LICENSE).
#   docker build -f docker/Dockerfile -t volmesh .           # or: bash docker/test-image.sh (builds, then tests)
#   docker run --rm -v "$PWD:/data" volmesh info /data/scan.nrrd
#   docker run --rm -v "$PWD:/data" volmesh mesh /data/seg.nrrd -o /data/seg.vtu
#   docker run --rm -v "$PWD:/data" volmesh batch /data/cases.csv --out /data/runs --jobs 4
#   docker run --rm -v "$PWD:/data" volmesh mesh /usr/local/share/volmesh/testdata/skull_2.9.inr --iso 2.9 -o /data/skull.vtu
# Apptainer/Singularity: apptainer build volmesh.sif docker-daemon://volmesh:latest
#   (or from an archive: podman save volmesh -o volmesh.tar (or docker save); apptainer build volmesh.sif docker-archive://volmesh.tar),
#   then ./volmesh.sif mesh seg.nrrd -o seg.vtu (the .sif runs the entrypoint).
# Kubernetes: a Job whose container runs this image with args ["batch", "/data/cases.csv", "--out", "/data/runs"]
#   on a shared volume; an indexed Job (completionMode: Indexed) gives each pod one case with
#   command ["sh", "-c", "exec volmesh batch /data/cases.csv --out /data/runs --case-index $((JOB_COMPLETION_INDEX + 1))"]
#   as the SLURM array script does (README, "Container").
#
# Two stages: the build stage has the -dev packages (VTK's alone pull in Java and Qt, 3 GB in all); the
# runtime stage only the packages of the shared libraries the two programs load: 777 MB (3.3 GB before).
# ccache: the build uses the compiler cache at /root/.cache/ccache with CCACHE_BASEDIR=/src/volmesh and
# LANG=C.UTF-8 (ccache hashes LANG: a host shell's usual value), so a cache mounted there at build time
# (podman build -v ~/.cache/ccache:/root/.cache/ccache, as docker/test-image.sh does) is reused: a rebuild
# after a source change compiles in 20 s instead of 7.5 min on 2 cores. Entries of a host checkout's build/
# (CCACHE_BASEDIR the checkout, as docker/build.sh sets) hit too if the host's -dev packages and headers are
# the image's (Debian's latest point release). Without the mount the build starts from an empty cache.

FROM debian:bookworm AS build
# The dependency script alone first, so that a change to the sources does not reinstall the packages.
COPY docker/install-deps.sh /src/volmesh/docker/install-deps.sh
RUN bash /src/volmesh/docker/install-deps.sh --build && rm -rf /var/lib/apt/lists/*
# What CMake reads (no tests: VOLMESH_TESTS=OFF), so that editing the README, docker/ or tests/ keeps the
# compiled layer.
COPY CMakeLists.txt LICENSE /src/volmesh/
COPY modules /src/volmesh/modules
COPY pipelines /src/volmesh/pipelines
COPY testdata /src/volmesh/testdata
# Only the two programs (not the Python module, the tests or the fuzz replayer), then the files the
# runtime stage copies, gathered in /opt/volmesh.
RUN export LANG=C.UTF-8 CCACHE_DIR=/root/.cache/ccache CCACHE_BASEDIR=/src/volmesh CCACHE_STATSLOG=/tmp/ccache-stats.log \
 && cmake -S /src/volmesh -B /src/volmesh/build -G Ninja -DCMAKE_BUILD_TYPE=Release -DVOLMESH_TESTS=OFF \
 && cmake --build /src/volmesh/build -j "$(nproc)" --target volmesh VolmeshTetMesh \
 && { echo "ccache, this build:"; ccache --show-log-stats || true; } \
 && install -D -m 755 /src/volmesh/build/bin/volmesh /opt/volmesh/bin/volmesh \
 && install -D -m 755 /src/volmesh/build/slicer/VolmeshTetMesh /opt/volmesh/lib/volmesh/slicer/VolmeshTetMesh \
 && mkdir -p /opt/volmesh/share/volmesh \
 && cp -r /src/volmesh/pipelines/workflow /src/volmesh/pipelines/slurm /src/volmesh/testdata /opt/volmesh/share/volmesh/ \
 && install -D -m 644 /src/volmesh/LICENSE /opt/volmesh/share/doc/volmesh/LICENSE \
 && rm -rf /src/volmesh/build

FROM debian:bookworm
# The Debian packages owning the libraries the two programs are linked to (readelf -d: NEEDED, then
# dpkg -S); apt brings what those need in turn. Snakemake and python3 are not here: the workflow and the
# SLURM script run where snakemake and sbatch are, calling the image's volmesh (README, "Container").
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libvtk9.1 libinsighttoolkit5.2 libgdcm3.0 libopenvdb10.0 libimath-3-1-29 libtbb12 libblosc1 \
      libgmp10 zlib1g libstdc++6 \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin /var/cache/debconf/*-old
COPY --from=build /opt/volmesh/ /usr/local/
# Fails the build if a library is missing (ldd's "not found") or a program does not start.
RUN ! ldd /usr/local/bin/volmesh /usr/local/lib/volmesh/slicer/VolmeshTetMesh | grep 'not found' \
 && volmesh --version && VolmeshTetMesh_xml=$(/usr/local/lib/volmesh/slicer/VolmeshTetMesh --xml) \
 && test -n "$VolmeshTetMesh_xml"

WORKDIR /data
ENTRYPOINT ["volmesh"]
CMD ["--help"]
