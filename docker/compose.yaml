# Runs Inhabit in containers: the server and a client that asks it for the demo sequence and
# writes the streamed frames to ./out. Fast DDS's shared-memory transport needs a shared /dev/shm
# between containers and the same host network identity; containers rarely have both, so every
# service uses the UDP-only profile (docker/fastdds-udp.xml), discovering each other by multicast
# on the compose network.
#   docker compose -f docker/compose.yaml up --build --abort-on-container-exit
services:
  inhabitd:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: inhabit:latest
    command: ["inhabitd", "--config", "/opt/inhabit/etc/inhabitd.toml"]
    environment:
      FASTRTPS_DEFAULT_PROFILES_FILE: /opt/inhabit/etc/fastdds-udp.xml
    volumes:
      - inhabit-cache:/var/cache/inhabit # navmeshes and SDFs survive restarts
    healthcheck:
      test: ["CMD", "inhabit", "--timeout", "5", "status"]
      interval: 10s
      timeout: 10s
      start_period: 60s
      retries: 3
    stop_signal: SIGTERM
    stop_grace_period: 20s

  client:
    image: inhabit:latest
    depends_on:
      inhabitd:
        condition: service_healthy
    # Writes into the host's ./out bind mount, which the image's unprivileged user cannot.
    user: root
    command:
      - inhabit
      - --timeout
      - "60"
      - synth
      - --scene
      - living_room.json
      - --start
      - 3,0.4
      - --task
      - sit_on:stool
      - --task
      - wait:2
      - --task
      - stand_up
      - --task
      - sit_on:chair
      - --task
      - wait:2
      - --task
      - stand_up
      - --task
      - lie_on:bed
      - --bvh
      - /out/demo-sequence.bvh
      - --jsonl
      - /out/demo-sequence.jsonl
    environment:
      FASTRTPS_DEFAULT_PROFILES_FILE: /opt/inhabit/etc/fastdds-udp.xml
    volumes:
      - ./out:/out

  # The offline pipeline demo (no DDS): inhabit-demo --no-service.
  demo:
    image: inhabit:latest
    profiles: [demo]
    command: ["inhabit-demo", "--no-service"]

volumes:
  inhabit-cache:
