# An example CI matrix (GitHub Actions syntax) that runs a teleopbench scenario suite in 4 deterministic shards and
# merges their JUnit reports. Copy it into .github/workflows/ of a project that uses teleopbench; the other CI systems
# that have a matrix (GitLab's parallel:matrix, Buildkite's parallelism) follow the same shape.
name: scenarios
on: [push, pull_request]
jobs:
  shard:
    runs-on: ubuntu-latest
    container: debian:12
    strategy:
      fail-fast: false            # every shard reports, even when one fails
      matrix:
        shard: [1, 2, 3, 4]
    steps:
      - uses: actions/checkout@v4
      - run: apt-get update && apt-get install -y sudo git && scripts/setup.sh
      - run: cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DTB_BUILD_TESTS=OFF -DTB_BUILD_BENCHMARKS=OFF
      - run: cmake --build build -j2 --target teleopbench
      - run: >
          build/sim/teleopbench test tests/scenarios --jobs 2 --shard ${{ matrix.shard }}/4
          --out out/shard-${{ matrix.shard }} --junit out/shard-${{ matrix.shard }}.xml
      - if: always()
        uses: actions/upload-artifact@v4
        with:
          name: shard-${{ matrix.shard }}
          path: out/
  merge:
    needs: shard
    if: always()
    runs-on: ubuntu-latest
    container: debian:12
    steps:
      - uses: actions/checkout@v4
      - run: apt-get update && apt-get install -y sudo git && scripts/setup.sh
      - run: cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DTB_BUILD_TESTS=OFF -DTB_BUILD_BENCHMARKS=OFF
      - run: cmake --build build -j2 --target teleopbench
      - uses: actions/download-artifact@v4
        with:
          path: shards/
      - run: build/sim/teleopbench test --merge-junit scenarios.xml shards/*/shard-*.xml
      - uses: actions/upload-artifact@v4
        with:
          name: scenarios-junit
          path: scenarios.xml
