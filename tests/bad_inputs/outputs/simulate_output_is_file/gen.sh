#!/bin/sh
echo "not a folder" > "$1/plain_file"
