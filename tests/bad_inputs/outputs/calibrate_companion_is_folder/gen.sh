#!/bin/sh
mkdir -p "$1/result-geometry.yaml"
