# A buckrl run across hosts: the same image on every host, host networking, unicast discovery
# (multicast fails on many cloud and overlay networks; on one LAN segment it works too, see the
# README's Scaling section). Start the learner on one host and actors on the others; each host
# names the others in BUCKRL_PEERS.
#
#   host A (learner, 10.0.0.1):
#     BUCKRL_PEERS=10.0.0.2,10.0.0.3 BUCKRL_INTERFACE=eth0 \
#       docker-compose -f deploy/docker-compose.hosts.yml up learner
#   hosts B and C (actors):
#     BUCKRL_PEERS=10.0.0.1 BUCKRL_INTERFACE=eth0 \
#       docker-compose -f deploy/docker-compose.hosts.yml up --scale actor=4 actor
#
# Every host needs the keystore of one `buckrl security init` in BUCKRL_KEYSTORE (copy it from the
# host that made it; an actor host needs only identity_ca.pem, permissions_ca.pem,
# governance.p7s and the actor_* and permissions_actor.p7s files). Settings as in
# docker-compose.yml, plus BUCKRL_PEERS and BUCKRL_INTERFACE (both required).

x-buckrl: &buckrl
  image: ${BUCKRL_IMAGE:-buckrl}
  user: "${BUCKRL_UID:-1000}:${BUCKRL_GID:-1000}"
  init: true
  network_mode: host

services:
  learner:
    <<: *buckrl
    volumes:
      - ${BUCKRL_KEYSTORE:-../keystore}:/keystore:ro
      - ${BUCKRL_RUNS:-../runs}:/runs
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
      - --peers
      - ${BUCKRL_PEERS:?set BUCKRL_PEERS to the actor hosts' addresses}
      - --interface
      - ${BUCKRL_INTERFACE:?set BUCKRL_INTERFACE to this host's network interface}
      - --security
      - /keystore
      - --max-transitions
      - "${BUCKRL_TRANSITIONS:-0}"
      - --expect-actors
      - "${BUCKRL_ACTORS:-2}"
      - --eval-every
      - "0"
      - --final-report
    restart: "no"

  actor:
    <<: *buckrl
    volumes:
      - ${BUCKRL_KEYSTORE:-../keystore}:/keystore:ro
    command:
      - buckrl-actor
      - --config
      - /opt/buckrl/deploy/configs/${BUCKRL_CONFIG:-default}.toml
      - --run-id
      - ${BUCKRL_RUN_ID:-compose}
      - --domain
      - "${BUCKRL_DOMAIN:-0}"
      - --peers
      - ${BUCKRL_PEERS:?set BUCKRL_PEERS to the learner host's address}
      - --interface
      - ${BUCKRL_INTERFACE:?set BUCKRL_INTERFACE to this host's network interface}
      - --security
      - /keystore
      - --actor-index
      - auto
      - --learner-timeout
      - "120"
    restart: on-failure
