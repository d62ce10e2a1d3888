#!/bin/sh
ln -s "$1/nowhere/dataset" "$1/link"
