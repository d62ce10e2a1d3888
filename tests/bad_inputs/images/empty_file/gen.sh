# an empty image file
c="$(dirname "$0")/../../common"
: > "$1/view.jpg"
