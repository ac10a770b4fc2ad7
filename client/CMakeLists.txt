# client/: inhabit::Client (depends only on idl/) and the inhabit CLI arrive with the service issue.
