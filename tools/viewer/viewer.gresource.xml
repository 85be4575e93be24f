<?xml version="1.0" encoding="UTF-8"?>
<!-- The viewer's files, compiled into ppd-diary: serve needs nothing on disk. -->
<gresources>
  <gresource prefix="/org/ppd/viewer">
    <file>index.html</file>
    <file>viewer.css</file>
    <file>viewer.js</file>
    <file>favicon.svg</file>
  </gresource>
</gresources>
