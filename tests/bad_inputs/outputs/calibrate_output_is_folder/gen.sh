#!/bin/sh
mkdir -p "$1/results"
