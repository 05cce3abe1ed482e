# One machine, several containers on one network, discovery through a Fast DDS discovery server (no multicast):
#   docker compose -f docker/compose.yaml up --build
# The eval client writes its HTML report to the `reports` volume (docker compose cp eval:/reports ./reports).
# Containers do not share /dev/shm, so every process runs UDP only (--no-shm).
x-ans: &ans
  image: ans:latest
  build:
    context: ..
    dockerfile: docker/Dockerfile
  networks: [ans]
  volumes:
    - scenes:/data
    - reports:/reports

services:
  scenes:  # one-shot: a small val split with PointNav episodes (kept in the `scenes` volume)
    <<: *ans
    command: ["--log-level", "warn", "scenes", "generate", "--split", "val", "--count", "7", "--seed", "1",
              "--episodes", "5", "--out", "/data"]

  discovery:
    <<: *ans
    command: ["discovery", "--address", "0.0.0.0", "--port", "11811"]

  server:
    <<: *ans
    depends_on:
      scenes: {condition: service_completed_successfully}
      discovery: {condition: service_started}
    command: ["server", "--scenes", "/data/val", "--envs", "8", "--seed", "1",
              "--discovery-server", "discovery:11811", "--no-shm"]

  worker-1: &worker
    <<: *ans
    depends_on: [server]
    command: ["agent", "--policy", "fbe", "--envs", "2", "--discovery-server", "discovery:11811", "--no-shm",
              "--wait", "120"]
  worker-2: *worker

  eval:
    <<: *ans
    depends_on: [server]
    command: ["eval", "--scenes", "/data/val", "--episodes", "7", "--steps", "500", "--policy", "fbe", "--envs", "2",
              "--seed", "1", "--report", "/reports/eval", "--discovery-server", "discovery:11811", "--no-shm",
              "--wait", "120"]

networks:
  ans: {}

volumes:
  scenes: {}
  reports: {}
