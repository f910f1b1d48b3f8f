//! PNG files decoded for comparison: what a server or a command wrote, as 8-bit samples.

/// A decoded 8-bit image: width, height, channels (3 or 4), samples.
pub struct Image {
    pub width: usize,
    pub height: usize,
    pub channels: usize,
    pub data: Vec<u8>,
}

/// Decodes `bytes` (`what` names them in a failure) to 8-bit RGB or RGBA samples, row by row.
pub fn decode_png(bytes: &[u8], what: &str) -> Image {
    let mut decoder = ::png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(::png::Transformations::normalize_to_color8());
    let mut reader = decoder
        .read_info()
        .unwrap_or_else(|e| panic!("{what} is not a PNG: {e}"));
    let mut buf = vec![0u8; reader.output_buffer_size().unwrap()];
    let frame = reader
        .next_frame(&mut buf)
        .unwrap_or_else(|e| panic!("{what}: corrupt PNG: {e}"));
    let channels = frame.color_type.samples();
    let (width, height) = (frame.width as usize, frame.height as usize);
    let mut data = Vec::with_capacity(width * height * channels);
    for line in buf[..frame.buffer_size()].chunks_exact(frame.line_size) {
        data.extend_from_slice(&line[..width * channels]);
    }
    assert!(
        channels == 3 || channels == 4,
        "{what}: {:?} PNG, not RGB",
        frame.color_type
    );
    Image {
        width,
        height,
        channels,
        data,
    }
}
