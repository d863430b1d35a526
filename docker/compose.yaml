# docker compose -f docker/compose.yaml up   → http://127.0.0.1:8080/
services:
  stance:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    ports:
      - "127.0.0.1:8080:8080"
    volumes:
      - stance-data:/var/lib/stance
    restart: unless-stopped
volumes:
  stance-data:
