#!/bin/sh
# Another run holds the staging folder: flock(1) keeps it locked for 20 s.
mkdir -p "$1/.dataset.partial"
flock "$1/.dataset.partial" sleep 20 < /dev/null > /dev/null 2>&1 &
sleep 0.3
