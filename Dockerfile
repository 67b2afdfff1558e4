# The same set-up as `make build` on a fresh Debian 12, then the tests by default.
#   docker build -t euroc .   &&   docker run --rm euroc            (make test)
#   docker run --rm euroc make demo
FROM debian:bookworm
ENV DEBIAN_FRONTEND=noninteractive LANG=C.UTF-8
RUN apt-get update -q && apt-get install -y -q --no-install-recommends make ca-certificates \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /euroc
# the package lists first: a source edit reuses the layer with the Debian packages and venv
COPY scripts/setup.sh scripts/debian-packages.txt scripts/
COPY requirements.txt ./
RUN bash scripts/setup.sh --deps
COPY . .
RUN make build
CMD ["make", "test"]
