# a 300 MiB file (sparse): refused before it is read
c="$(dirname "$0")/../../common"
truncate -s 300M "$1/view.jpg"
