# A buckrl training run under docker-compose (Debian 12's docker-compose 1.29 or later):
#
#   docker build -f deploy/docker/Dockerfile -t buckrl .          # once, from the repo root
#   mkdir -p runs keystore && chown 1000:1000 runs keystore       # or set BUCKRL_UID/GID
#   docker-compose -f deploy/docker-compose.yml up --scale actor=4
#   docker-compose -f deploy/docker-compose.yml run --rm monitor stats
#   docker-compose -f deploy/docker-compose.yml down
#
# The learner hands every actor container its index and epsilon when it joins (actors are
# started with --actor-index auto), so scaling needs no editing; a crashed actor container is
# restarted and takes its dead predecessor's index. DDS runs over multicast on the project's
# bridge network, authenticated and encrypted with the keystore in BUCKRL_KEYSTORE (made on the
# first `up` by the keystore service, mounted read-only everywhere else). The run ends by itself
# when the learner reaches its budget: best.ckpt, curves and report.txt (best.ckpt beside the
# Table II PI and the strongest baseline) are in BUCKRL_RUNS/BUCKRL_RUN_ID on the host.
#
# Settings (environment variables, with their defaults):
#   BUCKRL_IMAGE        buckrl                      the image built above
#   BUCKRL_RUN_ID       compose                     runs with different ids never mix
#   BUCKRL_DOMAIN       0                           DDS domain id
#   BUCKRL_CONFIG       default                     a config in deploy/configs (name, no .toml)
#   BUCKRL_TRANSITIONS  0                           transitions to train on (0: the config's
#                                                   train.total_env_steps)
#   BUCKRL_ACTORS       2                           actors the epsilons are spread over
#   BUCKRL_RUNS         ../runs                     the host folder that receives the run
#   BUCKRL_KEYSTORE     ../keystore                 the host folder of the DDS Security keystore
#   BUCKRL_UID/GID      1000                        the user the containers run as

x-buckrl: &buckrl
  image: ${BUCKRL_IMAGE:-buckrl}
  user: "${BUCKRL_UID:-1000}:${BUCKRL_GID:-1000}"
  init: true
  volumes:
    - ${BUCKRL_KEYSTORE:-../keystore}:/keystore:ro

services:
  keystore:
    image: ${BUCKRL_IMAGE:-buckrl}
    user: "${BUCKRL_UID:-1000}:${BUCKRL_GID:-1000}"
    volumes:
      - ${BUCKRL_KEYSTORE:-../keystore}:/keystore
    command: ["buckrl", "security", "init", "/keystore", "--if-missing"]

  learner:
    <<: *buckrl
    volumes:
      - ${BUCKRL_KEYSTORE:-../keystore}:/keystore:ro
      - ${BUCKRL_RUNS:-../runs}:/runs
    depends_on:
      keystore:
        condition: service_completed_successfully
    command:
      - buckrl-learner
      - --config
      - /opt/buckrl/deploy/configs/${BUCKRL_CONFIG:-default}.toml
      - --run-id
      - ${BUCKRL_RUN_ID:-compose}
      - --run-dir
      - /runs/${BUCKRL_RUN_ID:-compose}
      - --domain
      - "${BUCKRL_DOMAIN:-0}"
      - --multicast
      - --security
      - /keystore
      - --max-transitions
      - "${BUCKRL_TRANSITIONS:-0}"
      - --expect-actors
      - "${BUCKRL_ACTORS:-2}"
      - --eval-every
      - "0"
      - --final-report
    # Healthy once the learner ingests transitions (a monitor participant asks it over DDS).
    healthcheck:
      test:
        - CMD
        - buckrl
        - monitor
        - health
        - --run-id
        - ${BUCKRL_RUN_ID:-compose}
        - --domain
        - "${BUCKRL_DOMAIN:-0}"
        - --multicast
        - --security
        - /keystore
        - --duration
        - "10"
      interval: 5s
      timeout: 20s
      start_period: 10s
      retries: 3
    restart: "no"

  actor:
    <<: *buckrl
    depends_on:
      keystore:
        condition: service_completed_successfully
    command:
      - buckrl-actor
      - --config
      - /opt/buckrl/deploy/configs/${BUCKRL_CONFIG:-default}.toml
      - --run-id
      - ${BUCKRL_RUN_ID:-compose}
      - --domain
      - "${BUCKRL_DOMAIN:-0}"
      - --multicast
      - --security
      - /keystore
      - --actor-index
      - auto
      - --learner-timeout
      - "120"
    # A crashed actor is restarted (it takes its old index); one the finished run stopped
    # exits 0 and stays down.
    restart: on-failure

  # docker-compose run --rm monitor stats | topics | echo TOPIC | hz TOPIC | health
  monitor:
    <<: *buckrl
    profiles: ["tools"]
    entrypoint:
      - sh
      - -c
      - >-
        exec buckrl monitor "$$@" --run-id "${BUCKRL_RUN_ID:-compose}"
        --domain "${BUCKRL_DOMAIN:-0}" --multicast --security /keystore
      - monitor
    command: ["stats"]
