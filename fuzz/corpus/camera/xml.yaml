<?xml version="1.0"?>
<opencv_storage><image_width>3</image_width></opencv_storage>
