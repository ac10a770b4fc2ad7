# Runs Inhabit in containers. Fast DDS's shared-memory transport needs a shared /dev/shm
# between containers and the same host network identity; containers rarely have both, so
# every service uses the UDP-only profile (docker/fastdds-udp.xml).
# Today this runs the demo job; the DDS server (inhabitd) and a client service join here
# when the service issue lands.
services:
  demo:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: inhabit:latest
    command: ["inhabit-demo"]
    environment:
      FASTRTPS_DEFAULT_PROFILES_FILE: /opt/inhabit/etc/fastdds-udp.xml
