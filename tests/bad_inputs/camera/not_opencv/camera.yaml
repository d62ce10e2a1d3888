image_width: [1024
