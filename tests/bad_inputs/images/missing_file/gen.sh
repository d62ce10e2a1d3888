# an image that does not exist
c="$(dirname "$0")/../../common"
:
