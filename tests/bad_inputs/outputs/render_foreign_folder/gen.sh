#!/bin/sh
mkdir -p "$1/home"
echo "my notes" > "$1/home/notes.txt"
